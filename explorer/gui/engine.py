"""The explorer's calls into the solver, with in-memory caches; no physics of its own.

Everything here runs on the explorer's single worker thread (:mod:`tyremodal.explorer.gui.state`). A
request (:class:`~tyremodal.explorer.gui.state.Params`) becomes, in stages:

1. a :class:`BasisBundle`: the modal basis about the (loaded) state
   (``tyremodal.solver.pipeline.modal_basis``, disk-cached), the display surface, the static
   deformed shape and the contact patch;
2. a :class:`FastResult`: the rotating model at the requested speed and its complex modes (this is
   the part that must follow a slider within 150 ms);
3. the slower plots' data: Campbell diagram, point FRF at the contact patch, dispersion map.

A basis of the 3D torus or of an imported mesh (``kind = "mesh"``) takes minutes; it is computed
in a child process so that it can be cancelled (the child fills the disk cache; the worker then
loads it from there). An imported mesh is drawn as the outer boundary of its volume mesh
(:func:`tyremodal.solver.interop.mesh_surface.model_surface`).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import subprocess
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tyremodal.solver.eigen.modes import ModalBasis
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.memory import check_fits
from tyremodal.solver.pipeline import modal_basis, spinning_states
from tyremodal.solver.presets import RingPreset, is_free_ring
from tyremodal.solver.rolling.campbell import CampbellResult, TrackingError, campbell, track_pair
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.frf import (
    DispersionResult,
    FRFResult,
    dispersion,
    frf,
    probe,
    tread_node_at,
)
from tyremodal.solver.rolling.mechanisms import cavity_radius
from tyremodal.solver.rolling.rotating import ComplexModes, RotatingModel, rotating_model
from tyremodal.solver.rolling.speed import (
    KMH_PER_M_S,
    omega_from_kmh,
    rolling_radius_of,
    tread_radius,
)
from tyremodal.solver.static.equilibrium import solve_inflation, solve_loaded
from tyremodal.solver.static.road_contact import patch_points

from .child import run_child
from .reduced import ReducedSource
from .scene import ContactGeometry, TyreSurface, preset_mesh, surface_for
from .spin_states import BackgroundStates, StatesJob
from .state import Check, Params, Superseded
from .userfiles import Catalogue

__all__ = [
    "BasisBundle",
    "Engine",
    "FastResult",
    "follow_mode",
    "mode_rows",
    "prestress_text",
    "split_summary",
    "split_text",
]

log = logging.getLogger(__name__)

BACKGROUND_KINDS = ("torus", "ring")
"""Subprocess kinds whose consistent spinning states are computed in the background (the ring
only when a test declares it slow); an imported mesh keeps the linear prestress."""

Progress = Callable[[float | None, str], None]


def _no_progress(fraction: float | None, text: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class BasisBundle:
    """A modal basis with what the display needs.

    Attributes
    ----------
    key : tuple
        :meth:`Params.basis_key` it was made for.
    preset : RingPreset | TorusPreset
        The preset (pressure override applied).
    basis : ModalBasis
        Elastic modes (rigid-body modes removed), about the (loaded) state.
    road_stiffness : ndarray or None
        Reduced linearised road springs for a loaded basis (added to the rotating model).
    surface : TyreSurface
    static_u : ndarray, (ns, 3)
        Static displacement of the surface nodes from the reference (m).
    static_exact : bool
        False when the static shape is a visual approximation (torus: contact flattening only).
    contact : ContactGeometry
    radius : float
        Mean tread radius R (m) (the display's length scale).
    rolling_radius : float
        Effective rolling radius R_e = R − δ/3 (m): Ω = v / R_e
        (``tyremodal.solver.rolling.speed``).
    inflatable : bool
        The model's own preset is inflated (p > 0): the pressure control applies, also when
        it is set to 0.
    surface_shapes : ndarray, (ns, 3, m)
        Mode shapes at the surface nodes.
    cavity_radius : float
        Default mean cavity radius (m).
    info : dict
        Timings and cache provenance.
    """

    key: tuple
    preset: object
    basis: ModalBasis
    road_stiffness: np.ndarray | None
    surface: TyreSurface
    static_u: np.ndarray
    static_exact: bool
    contact: ContactGeometry
    radius: float
    rolling_radius: float
    inflatable: bool
    surface_shapes: np.ndarray
    cavity_radius: float
    info: dict = field(default_factory=dict)

    @property
    def has_pressure(self) -> bool:
        return bool(getattr(self.preset, "pressure", 0.0) > 0)

    @property
    def deflection_mm(self) -> float:
        return 1e3 * float(self.basis.deflection)

    def mode_shape(self, modes: ComplexModes, index: int) -> np.ndarray:
        """Complex shape of one complex mode at the surface nodes, (ns, 3): Φ_s · z."""
        return np.einsum("ncm,m->nc", self.surface_shapes, modes.vectors[:, index])


@dataclass(frozen=True, eq=False)
class FastResult:
    """The rotating model at one speed and its complex modes."""

    params: Params
    generation: int
    bundle: BasisBundle
    speed: float  # Ω (rad/s)
    rot: RotatingModel
    modes: ComplexModes
    seconds: float
    prestress_job: StatesJob | str | None = None  # why the linear model is shown (slow kinds)

    @property
    def speed_ms(self) -> float:
        return self.params.speed_kmh / KMH_PER_M_S

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz


def mode_rows(modes: ComplexModes) -> list[dict]:
    """One row per complex mode: frequency, signed harmonic, wave kind and purity, ζ, stability.

    ``harmonic`` is the dominant signed harmonic (+n forward, −n backward,
    :func:`tyremodal.solver.rolling.rotating.travelling_wave_labels`), ``purity`` its energy share
    and ``label`` "forward" / "backward" / "standing", or "mixed" below :data:`PURITY_THRESHOLD`.
    """
    rows = []
    labels = modes.labels
    for j in range(modes.eigenvalues.size):
        rows.append(
            {
                "index": j,
                "frequency_hz": float(modes.frequencies_hz[j]),
                "n": int(modes.n[j]),
                "harmonic": int(modes.harmonic[j]),
                "direction": modes.direction[j],
                "purity": float(modes.purity[j]),
                "label": labels[j],
                "damping_ratio": float(modes.damping_ratio[j]),
                "stable": bool(modes.stable[j]),
            }
        )
    return rows


def follow_mode(prev: ComplexModes, new: ComplexModes, index: int) -> int:
    """The mode of ``new`` that continues mode ``index`` of ``prev`` (same basis): the largest
    MAC of their modal vectors, |z_oldᴴ z_new|² / (|z_old|² |z_new|²). Labels are no guide under
    load (several modes may share one), the shape is."""
    z = prev.vectors[:, index]
    w = new.vectors
    mac = np.abs(z.conj() @ w) ** 2 / (np.vdot(z, z).real * np.einsum("ij,ij->j", w.conj(), w).real)
    return int(np.argmax(mac))


def split_summary(fast: FastResult, n: int = 2) -> dict:
    """The n-wave pair of the unloaded tyre at rest, continued to the shown state, and its split.

    The pair comes from :func:`tyremodal.solver.rolling.campbell.track_pair` on the shown basis with
    the shown model's damping, road springs and centrifugal option (continued in load at rest, then
    in speed; cached per basis). It is reported as ``tracked`` only while its members are still
    n-waves: the backward member's dominant part −n (or a standing n wave) and the forward
    member's +n (or standing n); their purities are part of the answer. Otherwise, or when the
    continuation itself fails, ``tracked`` is False and ``reason`` says why; there is no
    fallback pair.

    Returns
    -------
    dict
        ``n``, ``tracked``; when tracked ``backward_hz``, ``forward_hz``, ``split_hz``
        (f_forward − f_backward), ``labels``, ``harmonic``, ``purity`` and ``index`` (the members'
        rows in :func:`mode_rows`); else ``reason``.
    """
    rot = fast.rot
    consistent = rot.states is not None  # continued on the rest basis, then matched
    try:
        pair = track_pair(
            fast.bundle.basis if consistent else rot.basis,
            rot.speed,
            n=n,
            damping=rot.damping,
            extra_stiffness=fast.bundle.road_stiffness if consistent else rot.extra_stiffness,
            centrifugal=rot.centrifugal,
            prestress="consistent" if consistent else "linear",
            states=rot.states,
        )
    except TrackingError as exc:
        return {"n": n, "tracked": False, "reason": str(exc)}
    problem = pair.problem()
    if problem is not None:
        return {"n": n, "tracked": False, "reason": problem}
    m = pair.modes
    labels = m.labels
    f = m.frequencies_hz
    return {
        "n": n,
        "tracked": True,
        "backward_hz": float(f[0]),
        "forward_hz": float(f[1]),
        "split_hz": float(f[1] - f[0]),
        "labels": labels,
        "harmonic": (int(m.harmonic[0]), int(m.harmonic[1])),
        "purity": (float(m.purity[0]), float(m.purity[1])),
        "index": (int(pair.index[0]), int(pair.index[1])),
    }


def prestress_text(fast: FastResult) -> str:
    """One short line: which prestress model gave the shown speed, and its certified bound.

    While a torus's consistent states are computed in the background (or where they are not
    computed, a loaded torus) the line says that the linear model is shown and why
    (``FastResult.prestress_job``, read live: its progress shows on every refresh)."""
    rot = fast.rot
    if not rot.centrifugal:
        return "Prestress: none (the thesis's model)"
    if rot.states is None and is_free_ring(fast.bundle.preset):
        return "Prestress: linear Ω²K_σ (the free thin ring: Bryan's split, see README)"
    job = fast.prestress_job
    if rot.states is None and job is not None:
        why = job if isinstance(job, str) else job.text()
        return f"Prestress: linear Ω²K_σ about rest, unchecked; {why}"
    if rot.states is None:
        return "Prestress: linear Ω²K_σ, not certified at this speed (no spinning states)"
    d = rot.states.describe(rot.speed)
    om = d["prestress_state_speed_rad_s"]
    model = "linear Ω²K_σ about rest" if om == 0.0 else f"spinning state at Ω_s = {om:.1f} rad/s"
    bound = 100 * d["prestress_error_bound"]
    return f"Prestress: {model} (within {bound:.2f} % of the spinning state)"


def split_text(split: dict) -> str:
    """One headline line of :func:`split_summary`."""
    if not split["tracked"]:
        return split["reason"]
    marks = [
        "" if lab != "mixed" else f" mixed {100 * p:.0f} %"
        for lab, p in zip(split["labels"], split["purity"], strict=True)
    ]
    return (
        f"n = {split['n']} split: {split['backward_hz']:.2f} / {split['forward_hz']:.2f} Hz "
        f"(Δ = {split['split_hz']:.2f} Hz"
        + (f"; {marks[0].strip() or 'clean'} / {marks[1].strip() or 'clean'}" if any(marks) else "")
        + ")"
    )


def _child_preset(kind: str, fields: dict):
    """The parent's preset rebuilt from its JSON fields (the same cache key): JSON made the
    tuples of a mesh preset (materials, axis, centre) lists; they are tuples again."""
    from tyremodal.solver.interop.mesh_preset import MeshPreset
    from tyremodal.solver.presets import TorusPreset

    if kind == "mesh":
        fields = dict(fields)
        fields["materials"] = tuple(tuple(m) for m in fields["materials"])
        fields["axis"], fields["centre"] = tuple(fields["axis"]), tuple(fields["centre"])
    return {"ring": RingPreset, "torus": TorusPreset, "mesh": MeshPreset}[kind](**fields)


def _basis_child(spec: dict) -> None:  # pragma: no cover - runs in the child process
    """Child process body: compute a basis into the disk cache, report one JSON line."""
    try:
        preset = _child_preset(spec["kind"], spec["preset"])
        modal_basis(preset, n_modes=spec["n_modes"], pressure=spec["pressure"], load=spec["load"])
        print(json.dumps({"status": "ok"}), flush=True)
    except Exception as exc:
        print(
            json.dumps({"status": "error", "message": f"{type(exc).__name__}: {exc}"}), flush=True
        )


class Engine:
    """Solver calls with small in-memory caches (bases, meshes, static shapes, Campbell)."""

    def __init__(
        self,
        *,
        max_bases: int = 6,
        subprocess_kinds: tuple[str, ...] = ("torus", "mesh"),
        catalogue: Catalogue | None = None,
        memory_limit_bytes: int | None = None,
        reduced: ReducedSource | None = None,
    ):
        self.reduced = reduced if reduced is not None else ReducedSource()  # tori under load
        self.catalogue = catalogue if catalogue is not None else Catalogue()
        self.memory_limit_bytes = (
            memory_limit_bytes  # None: tyremodal.solver.memory's default share
        )
        self._bases: OrderedDict[tuple, BasisBundle] = OrderedDict()
        self._max_bases = max_bases
        self._campbell: OrderedDict[tuple, CampbellResult] = OrderedDict()
        self._states: OrderedDict[tuple, object] = OrderedDict()
        self._to_rest: dict = {}
        self._frf: OrderedDict[tuple, FRFResult] = OrderedDict()
        self._dispersion: OrderedDict[tuple, DispersionResult] = OrderedDict()
        self.frf_count = 0  # FRFs computed (not served from the cache)
        self.dispersion_count = 0
        self._models: dict = {}
        self._lock = threading.Lock()
        self.subprocess_kinds = subprocess_kinds
        self.fast_count = 0
        self.child: subprocess.Popen | None = None  # the last basis child process
        # the consistent spinning states of the subprocess kinds (the torus), in the background;
        # the app sets ``spin_jobs.on_change`` to recompute when they are ready
        self.spin_jobs = BackgroundStates()

    # ---------------------------------------------------------------- presets and bases
    def base_preset(self, params: Params):
        """The catalogue's preset of a request (no override; raises PresetError/ValueError)."""
        return self.catalogue.preset(params.model)

    def preset(self, params: Params):
        """The preset of a request, pressure override applied (raises PresetError/ValueError)."""
        preset = self.base_preset(params)
        if params.pressure_kpa is not None and preset.pressure > 0:
            preset = preset.with_options(pressure=float(params.pressure_kpa) * 1e3)
        return preset

    def bundle(self, params: Params, check: Check, progress: Progress = _no_progress):
        key = params.basis_key()
        with self._lock:
            if key in self._bases:
                self._bases.move_to_end(key)
                return self._bases[key]
        t0 = time.perf_counter()
        base = self.base_preset(params)
        preset = self.preset(params)
        # refuse, before any allocation, a model whose estimated peak memory does not fit
        check_fits(preset, n_modes=int(params.n_modes), limit_bytes=self.memory_limit_bytes)
        load = float(params.load_n) if params.load_n > 0 else None
        if load is not None and is_free_ring(preset):
            raise ValueError(
                f"model {preset.name!r} is a free ring (no foundation): it cannot carry a road "
                "load; set the load to 0 or choose a ring on a foundation (tyre-ring)"
            )
        pressure = preset.pressure if preset.pressure > 0 else None
        progress(
            None,
            f"modal basis of {preset.name} ({params.n_modes} modes"
            + (f", {load:g} N" if load else "")
            + ")",
        )
        answer = None  # the reduced model's online answer (tori under load, issue 12)
        if self.reduced is not None and self.reduced.applies(preset, load, key):
            answer = self._reduced_answer(params, preset, load, check, progress)
            full = answer.basis
        else:
            if preset.kind in self.subprocess_kinds:
                self._basis_in_child(params, preset, pressure, load, check, progress)
            full = modal_basis(preset, n_modes=int(params.n_modes), pressure=pressure, load=load)
        t1 = time.perf_counter()
        if check.basis_stale(key):
            raise Superseded()
        basis = full.elastic()
        mesh = self._mesh(preset)
        if not np.allclose(mesh.coords, basis.coords, atol=1e-9):
            raise RuntimeError("the basis's nodes do not match the preset's mesh")
        surface = surface_for(preset, mesh)
        progress(None, "static deformed shape")
        static_u, exact, road_y = self._static(preset, basis, surface, pressure, load, check, key)
        contact = self._contact(basis, surface, static_u, road_y, load is not None)
        dim = basis.dim
        shapes = basis.shapes.reshape(-1, dim, basis.nmodes)[surface.nodes]
        if dim == 2:
            shapes = np.concatenate([shapes, np.zeros((shapes.shape[0], 1, shapes.shape[2]))], 1)
        radius = tread_radius(basis.coords, basis.tread_nodes)
        k_road = basis.road_stiffness() if load is not None else None
        bundle = BasisBundle(
            key=key,
            preset=preset,
            basis=basis,
            road_stiffness=k_road,
            surface=surface,
            static_u=static_u,
            static_exact=exact,
            contact=contact,
            radius=radius,
            rolling_radius=rolling_radius_of(basis),
            inflatable=bool(base.pressure > 0),
            surface_shapes=shapes,
            cavity_radius=cavity_radius(preset, radius),
            info={
                "basis_seconds": t1 - t0,
                "total_seconds": time.perf_counter() - t0,
                "cache_hit": bool(full.info.get("cache_hit")),
                "dof": int(full.free_dofs.size),
                "reduced": None if answer is None else answer.indicators(),
                "exact_requested": self.reduced is not None
                and self.reduced.is_exact_requested(key),
            },
        )
        with self._lock:
            self._bases[key] = bundle
            while len(self._bases) > self._max_bases:
                self._bases.popitem(last=False)
        return bundle

    def _reduced_answer(self, params, preset, load, check: Check, progress):
        """The reduced model's answer for a loaded torus (its offline stage once per preset)."""
        key = params.basis_key()

        def stale() -> None:
            if check.basis_stale(key):
                raise Superseded()

        return self.reduced.answer(
            preset, n_modes=int(params.n_modes), load=load, check=stale, progress=progress
        )

    def request_exact(self, params: Params) -> None:
        """Replace the reduced basis of ``params`` by the full solve on its next request."""
        key = params.basis_key()
        self.reduced.request_exact(key)
        with self._lock:
            self._bases.pop(key, None)

    def _basis_in_child(self, params, preset, pressure, load, check: Check, progress) -> None:
        """Fill the disk cache from a child process; terminate it when the request goes stale.

        The child and its cancellation: :func:`tyremodal.explorer.gui.child.run_child`.
        """
        key = params.basis_key()
        spec = {
            "kind": preset.kind,
            "preset": dataclasses.asdict(preset),
            "n_modes": int(params.n_modes),
            "pressure": pressure,
            "load": load,
        }
        t0 = time.monotonic()

        def on_poll(_lines: list[str]) -> None:
            if check.basis_stale(key):
                raise Superseded()
            progress(
                None,
                f"computing the modal basis of {preset.name}: "
                f"{time.monotonic() - t0:.0f} s (Cancel stops it)",
            )

        run_child(
            "tyremodal.explorer.gui.engine:_basis_child",
            spec,
            on_poll=on_poll,
            what="the basis computation",
            owner=self,
        )

    def _mesh(self, preset):
        """The preset's FE mesh (ring, torus), or an imported mesh's boundary surface (its FE
        model built once per mesh; the pressure does not change it)."""
        if preset.kind == "mesh":
            geometry = dataclasses.replace(preset, pressure=0.0, road_stiffness=1.0, materials=())
            k = ("mesh", preset.kind, repr(geometry))
        else:
            k = ("mesh", preset.kind, preset.source or preset.name, repr(preset))
        if k not in self._models:
            self._models[k] = preset_mesh(preset)
        return self._models[k]

    def _static(self, preset, basis, surface, pressure, load, check: Check, key):
        """Static displacement of the surface nodes, whether it is exact, and the road height."""
        carried = getattr(basis, "static_displacement", None)
        if carried is not None:  # a basis that carries its equilibrium (future solver versions)
            u = surface.node_rows(np.asarray(carried).reshape(-1, basis.dim))
            road_y = getattr(basis, "road_height", None)
            if road_y is None:
                road_y = self._touch_height(basis, surface, u) + basis.deflection
            return u, True, float(road_y)
        if isinstance(preset, RingPreset):
            mk = ("fe", preset.source or preset.name, repr(preset))
            if mk not in self._models:
                self._models[mk] = build_model(preset)
            model = self._models[mk]

            def cb(step, steps, it, res):
                if check.basis_stale(key):
                    raise Superseded()

            if load is not None:
                eq = solve_loaded(model, load=load, pressure=pressure, progress=cb)
                u = surface.node_rows(eq.displacement)
                return u, True, float(eq.contact.road_height)
            eq = solve_inflation(model, pressure=pressure)
            u = surface.node_rows(eq.displacement)
            return u, True, self._touch_height(basis, surface, u)
        # torus: the basis does not carry its equilibrium; draw the contact flattening only
        u = np.zeros((surface.nodes.size, 3))
        y_touch = self._touch_height(basis, surface, u)
        road_y = y_touch + (basis.deflection if load is not None else 0.0)
        if load is not None:
            y = basis.coords[surface.nodes, 1]
            u[:, 1] = np.maximum(road_y - y, 0.0)
        return u, load is None, float(road_y)

    @staticmethod
    def _touch_height(basis: ModalBasis, surface: TyreSurface, u: np.ndarray) -> float:
        y = basis.coords[surface.nodes, 1] + u[:, 1]
        return float(y.min())

    @staticmethod
    def _contact(basis, surface: TyreSurface, static_u, road_y: float, loaded: bool):
        road = basis.road
        if not loaded or road is None or road.nodes.size == 0:
            return ContactGeometry(road_y=road_y, loaded=False, patch_points=np.zeros((0, 3)))
        nodes = road.nodes[road.springs > 0]
        c = np.zeros((nodes.size, 3))
        c[:, : basis.dim] = basis.coords[nodes]
        idx = np.searchsorted(surface.nodes, nodes)
        ok = (idx < surface.nodes.size) & (
            surface.nodes[np.minimum(idx, surface.nodes.size - 1)] == nodes
        )
        c[ok] += static_u[idx[ok]]
        points = patch_points(c, road_height=road_y, width=surface.width, dim=basis.dim)
        return ContactGeometry(road_y=road_y, loaded=True, patch_points=points)

    # ---------------------------------------------------------------- fast stage
    @staticmethod
    def damping(params: Params) -> Damping:
        return Damping.modal(float(params.damping_pct) / 100.0)

    def fast(self, params: Params, generation: int, check: Check, progress=_no_progress):
        """Complex modes at the requested speed (the bundle is computed first if needed)."""
        bundle = self.bundle(params, check, progress)
        t0 = time.perf_counter()
        speed = omega_from_kmh(float(params.speed_kmh), radius_m=bundle.rolling_radius)
        states = self.states(bundle, params, speed) if params.centrifugal else None
        job = None if states is not None else self.states_note(bundle, params, speed)
        if states is not None:
            rot = rotating_model(
                bundle.basis,
                speed,
                damping=self.damping(params),
                prestress="consistent",
                states=states,
            )
        else:
            rot = rotating_model(
                bundle.basis,
                speed,
                damping=self.damping(params),
                extra_stiffness=bundle.road_stiffness,
                centrifugal=bool(params.centrifugal),
                prestress="linear",
            )
        modes = self._on_rest_basis(bundle, rot, rot.modes())
        self.fast_count += 1
        return FastResult(
            params=params,
            generation=generation,
            bundle=bundle,
            speed=speed,
            rot=rot,
            modes=modes,
            seconds=time.perf_counter() - t0,
            prestress_job=job,
        )

    def _states_top(self, bundle: BasisBundle, params: Params, speed: float) -> float:
        """The top speed (rad/s) the states must cover: the Campbell top speed, at least Ω."""
        top = omega_from_kmh(float(params.max_speed_kmh), radius_m=bundle.rolling_radius)
        return max(top, abs(speed))

    def states_note(self, bundle: BasisBundle, params: Params, speed: float):
        """Why a subprocess kind shows the linear model: its background job
        (:class:`~tyremodal.explorer.gui.spin_states.StatesJob`, read live), or a reason (str);
        None for the other kinds."""
        if bundle.preset.kind not in self.subprocess_kinds or not params.centrifugal:
            return None
        if bundle.preset.kind not in BACKGROUND_KINDS:
            return "the consistent states of an imported mesh are not computed here"
        if params.load_n > 0:
            return (
                "the consistent states of a loaded torus are not computed here (a loaded "
                "spinning state each takes minutes beyond the reduced model's basis; set the load "
                "to 0 for them)"
            )
        key = BackgroundStates.key(bundle.key, self._states_top(bundle, params, speed))
        return self.spin_jobs.job(key)

    def _states_spec(self, bundle: BasisBundle, params: Params, top: float) -> dict:
        preset = bundle.preset
        return {
            "kind": preset.kind,
            "preset": dataclasses.asdict(preset),
            "n_modes": int(params.n_modes),
            "pressure": preset.pressure if preset.pressure > 0 else None,
            "top_speed": float(top),
        }

    def states(self, bundle: BasisBundle, params: Params, speed: float):
        """The consistent spinning states of a bundle up to the Campbell top speed (and at
        least ``speed``), computed once per bundle (disk-cached bases).

        The kinds whose bases are computed in a child process (the torus: minutes per state)
        get them from a background child (:class:`~tyremodal.explorer.gui.spin_states.
        BackgroundStates`): None (the linear model, :func:`prestress_text` says so) until that
        child has filled the disk cache, then the states, loaded from there; a loaded torus and
        an imported mesh (``kind = "mesh"``: its spin axis and parts are not checked against the
        spinning-state solver) keep the linear model. None for the free ring too: its backward
        n = 2 wave passes standstill, where 0.5 % of a near-zero frequency needs a state every few
        rad/s (16 states reach 124 rad/s of the explorer's 213), while the linear model there
        reproduces thin-ring theory (Bryan's factor, tests/test_rotating.py)."""
        if is_free_ring(bundle.preset):
            return None
        top = self._states_top(bundle, params, speed)
        with self._lock:
            have = self._states.get(bundle.key)
        if have is not None and have.top_speed >= top:
            return have
        if bundle.preset.kind in self.subprocess_kinds:
            if params.load_n > 0 or bundle.preset.kind not in BACKGROUND_KINDS:
                return None
            key = BackgroundStates.key(bundle.key, top)
            if not self.spin_jobs.ready(key):
                self.spin_jobs.request(key, self._states_spec(bundle, params, top))
                return None
        load = float(params.load_n) if params.load_n > 0 else None
        pressure = bundle.preset.pressure if bundle.preset.pressure > 0 else None
        states = spinning_states(
            bundle.preset,
            top_speed=top,
            n_modes=int(params.n_modes),
            pressure=pressure,
            load=load,
        )
        for basis in states.bases[1:]:  # warm what a state change needs (the slider's budget)
            rot = rotating_model(basis, basis.rotating.state_speed, prestress="linear")
            self._on_rest_basis(bundle, rot, rot.modes())
        with self._lock:
            return self._remember(self._states, bundle.key, states, size=4)

    def _on_rest_basis(self, bundle: BasisBundle, rot: RotatingModel, modes: ComplexModes):
        """``modes`` with their vectors in the coordinates of the bundle's (rest) basis, which
        the display's surface shapes use: z_rest = Φ_rest⁺ Φ_state z (least squares on all DOFs;
        the identity when the rest state served the speed)."""
        if rot.basis is bundle.basis:
            return modes
        key = (bundle.key, id(rot.basis))
        t = self._to_rest.get(key)
        if t is None:
            t = np.linalg.lstsq(bundle.basis.shapes, rot.basis.shapes, rcond=None)[0]
            self._to_rest = {k: v for k, v in self._to_rest.items() if k[0] == bundle.key}
            self._to_rest[key] = t
        return dataclasses.replace(modes, vectors=t @ modes.vectors)

    # ---------------------------------------------------------------- plots' data
    def campbell(self, fast: FastResult, check: Check, n_speeds: int = 41) -> CampbellResult:
        p = fast.params
        top = omega_from_kmh(float(p.max_speed_kmh), radius_m=fast.bundle.rolling_radius)
        # the states of the fast stage (Campbell top and shown speed): one background job
        states = self.states(fast.bundle, p, fast.speed) if p.centrifugal else None
        key = (
            fast.bundle.key,
            float(p.damping_pct),
            float(p.max_speed_kmh),
            n_speeds,
            bool(p.centrifugal),
            states is not None,  # a torus's linear sweep is replaced once its states are ready
        )
        if key in self._campbell:
            return self._campbell[key]
        speeds = np.linspace(0.0, top, n_speeds)
        opts = (
            {"prestress": "consistent", "states": states}
            if states is not None
            else {"extra_stiffness": fast.bundle.road_stiffness, "prestress": "linear"}
        )
        res = campbell(
            fast.bundle.basis,
            speeds,
            damping=self.damping(p),
            centrifugal=bool(p.centrifugal),
            progress=lambda i, n: check(),
            **opts,
        )
        self._campbell[key] = res
        while len(self._campbell) > 8:
            self._campbell.popitem(last=False)
        return res

    @staticmethod
    def frequency_grid(fast: FastResult, n: int) -> np.ndarray:
        """Analysis frequencies (rad/s): up to the basis's top mode (≤ 500 Hz)."""
        fmax = min(float(fast.bundle.basis.frequencies_hz.max()) * 1.02, 500.0)
        return 2 * np.pi * np.linspace(max(fmax / n, 1.0), fmax, n)

    @staticmethod
    def _operating_key(fast: FastResult) -> tuple:
        """What the rotating model of a result depends on: basis, speed, damping, prestress."""
        p = fast.params
        return (
            fast.bundle.key,
            float(fast.speed),
            float(p.damping_pct),
            bool(p.centrifugal),
            fast.rot.prestress,  # the model of the speed (a torus's changes when states arrive)
        )

    @staticmethod
    def _remember(cache: OrderedDict, key: tuple, value, size: int = 8):
        cache[key] = value
        while len(cache) > size:
            cache.popitem(last=False)
        return value

    def point_frf(
        self,
        fast: FastResult,
        n: int = 900,
        *,
        drive_beta: float = -np.pi / 2,
        response_beta: float | None = None,
        direction: str = "radial",
    ) -> FRFResult:
        """Point or transfer FRF H(ω) = eᵣᵀ (−ω²M + iωG + K)⁻¹ e_d of the rotating model.

        Parameters
        ----------
        drive_beta, response_beta : float
            Angles (rad) of the drive and response tread nodes (−π/2: the contact patch);
            ``response_beta=None`` is the point FRF.
        direction : {"radial", "tangential", "axial"}
            Direction of both the force and the response.

        Served from a cache when the rotating model and the options have not changed (a
        transient run resubmits the same operating point).
        """
        p = fast.params
        response_beta = drive_beta if response_beta is None else response_beta
        key = (
            *self._operating_key(fast),
            p.frf_kind,
            n,
            float(drive_beta),
            float(response_beta),
            direction,
        )
        with self._lock:
            hit = self._frf.get(key)
        if hit is not None:
            return hit
        b = fast.bundle.basis
        e_in = probe(b, tread_node_at(b, drive_beta), direction)
        e_out = probe(b, tread_node_at(b, response_beta), direction)
        # at an unstable speed frf refuses (UnstableSpeedError): the FRF panel says why in its
        # tab, and the other panels still run
        res = frf(
            fast.rot, self.frequency_grid(fast, n), outputs=e_out, inputs=e_in, kind=p.frf_kind
        )
        self.frf_count += 1
        with self._lock:
            return self._remember(self._frf, key, res)

    def dispersion(self, fast: FastResult, n: int = 180) -> DispersionResult:
        """Dispersion map of the tread's radial FRFs (cached per operating point)."""
        key = (*self._operating_key(fast), n)
        with self._lock:
            hit = self._dispersion.get(key)
        if hit is not None:
            return hit
        b = fast.bundle.basis
        order = int(min(max(int(b.n.max()) + 1, 8), b.tread_beta.size // 2))
        res = dispersion(
            fast.rot, self.frequency_grid(fast, n), drive_beta=-np.pi / 2, max_order=order
        )
        self.dispersion_count += 1
        with self._lock:
            return self._remember(self._dispersion, key, res)


def instability_text(fast: FastResult) -> str | None:
    """Why the rotating model is unstable at this speed, in words (None when it is stable).

    A mode with Re λ > 0 grows as exp(Re λ · t); the text names the fastest-growing mode (its
    frequency, n, direction), its growth rate and doubling time ln 2 / Re λ, and the cause.
    """
    lam = np.asarray(fast.modes.eigenvalues)
    grow = np.flatnonzero(lam.real > 0)
    if grow.size == 0:
        return None
    m = fast.modes
    j = int(grow[np.argmax(lam.real[grow])])
    rate = float(lam.real[j])
    p = fast.params
    text = (
        f"**⚠ Unstable at {p.speed_kmh:.0f} km/h:** {grow.size} mode(s) grow instead of "
        f"decaying; the fastest, #{j + 1} ({m.frequencies_hz[j]:.2f} Hz, n = {int(m.n[j])}, "
        f"{m.direction[j]}), grows at Re λ = {rate:.3g} 1/s (amplitude doubles every "
        f"{np.log(2) / rate:.3g} s). "
    )
    if not p.centrifugal:
        text += (
            "Without the centrifugal prestress the spin softening −Ω²W outgrows the stiffness "
            "(the thesis's model): switch *Centrifugal prestress* on, or lower the speed."
        )
    else:
        text += (
            "Even with the centrifugal prestress the gyroscopic and convective terms of this "
            "model overcome its stiffness at this speed: lower the speed."
        )
    return text
