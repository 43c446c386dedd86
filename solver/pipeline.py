"""From a preset to a modal basis in one call, cached on disk.

``modal_basis(preset, n_modes=...)`` builds the FE model, solves the static state (inflation) and
computes the modes about it; a repeated call with the same inputs (and the same solver code) loads
the stored basis instead.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable

import scipy.sparse as sp

from .cache import cache_key, cached_arrays, store_entry
from .eigen.modes import ModalBasis, compute_modes
from .fe.model import build_model
from .presets import RingPreset, TorusPreset, load_preset
from .rolling.speed import KMH_PER_M_S, tread_radius
from .rolling.spinning import (
    FIRST_STEP_KMH,
    SpinningStates,
    solve_spinning,
    spinning_ladder,
    tangent_rate,
    with_certified_range,
)
from .static.equilibrium import solve_inflation, solve_loaded

__all__ = ["SPIN_TOP_KMH", "modal_basis", "preset_inputs", "spinning_states"]

SPIN_TOP_KMH = 400.0
"""Top speed of the prestress checks (km/h at the tread radius): above any tyre's rating (the
"Y" speed symbol is 300 km/h), so ``prestress="auto"`` is either checked against the consistent
spinning state at a speed a user asks for, or refuses it."""

log = logging.getLogger(__name__)


def preset_inputs(preset: RingPreset | TorusPreset) -> dict:
    """The physical and mesh inputs of a preset (its file path and description excluded)."""
    d = dataclasses.asdict(preset)
    d.pop("source", None)
    d.pop("description", None)
    d["kind"] = preset.kind
    return d


def modal_basis(
    model: str | RingPreset | TorusPreset,
    *,
    n_modes: int = 40,
    pressure: float | None = None,
    deflection: float | None = None,
    load: float | None = None,
    with_road: bool = False,
    centrifugal_speed: float = 0.0,
    method: str = "auto",
    spin_checks: int = 0,
    rate: bool = False,
    use_cache: bool = True,
) -> ModalBasis:
    """The modal basis of a preset about its inflated state.

    Parameters
    ----------
    model : str or preset
        Preset name, path, or a loaded preset.
    n_modes : int
        Number of modes (rigid-body modes included).
    pressure : float, optional
        Inflation pressure (Pa); default the preset's.
    deflection, load : float, optional
        Loaded state: road rise δ (m) or hub load F (N)
        (:func:`tyremodal.solver.static.equilibrium.solve_loaded`); neither gives the inflated,
        unloaded state.
    with_road : bool
        Include the linearised road springs in the eigenproblem (loaded states only).
    centrifugal_speed : float
        Ω (rad/s) of a spinning static state: unloaded, the consistent nonlinear spinning state
        (:func:`tyremodal.solver.rolling.spinning.solve_spinning`); loaded, the centrifugal load of
        :func:`tyremodal.solver.static.equilibrium.solve_loaded`.
    spin_checks : int
        0 (default): no checks, ``spin_range`` is None (the linear prestress model is used
        unchecked; ``prestress="auto"`` refuses such an unloaded basis). > 0 (e.g.
        :data:`tyremodal.solver.rolling.spinning.CHECK_STEPS` = 8): an unloaded basis's linear
        prestress model is checked against the consistent spinning state (modes re-solved about it)
        in steps of
        :data:`SPIN_TOP_KMH` / ``spin_checks`` until it is more than 0.5 % off
        (:func:`tyremodal.solver.rolling.spinning.with_certified_range`), and the range is cached
        with the basis; the basis itself comes from the ``spin_checks=0`` entry (cached as well).
        Costly: the seed-torus takes about two CPU minutes.
    rate : bool
        A spinning state (``centrifugal_speed`` > 0; loaded or not) only: the prestress operator
        ``centrifugal`` is the exact rate Φᵀ(dK_T/dΩ²)Φ of the spinning tangent
        (:func:`tyremodal.solver.rolling.spinning.tangent_rate`) instead of the linear K_σ, so that
        the linear correction (Ω² − Ω_s²)·centrifugal about the state is first-order exact
        (:func:`spinning_states` uses it).
    method : str
        Eigen-solver (see :func:`tyremodal.solver.eigen.modes.compute_modes`).
    use_cache : bool
        Read and write the on-disk cache.
    """
    preset = load_preset(model) if isinstance(model, str) else model
    if pressure is not None:
        preset = preset.with_options(pressure=float(pressure))
    if spin_checks < 0:
        raise ValueError(f"spin_checks = {spin_checks!r} must be ≥ 0")
    loaded = deflection is not None or load is not None
    checks = int(spin_checks) if not loaded else 0  # a loaded state has no range to measure
    rate = bool(rate) and bool(centrifugal_speed)
    inputs = dict(
        what="modal_basis",
        preset=preset_inputs(preset),
        n_modes=n_modes,
        method=method,
        deflection=deflection,
        load=load,
        with_road=with_road,
        centrifugal_speed=centrifugal_speed,
    )
    if checks:
        inputs.update(spin_checks=checks, spin_top_kmh=SPIN_TOP_KMH)
    if rate:
        inputs.update(prestress_operator="tangent rate")
    key = cache_key(**inputs)
    info: dict = {}

    def compute_range() -> dict:
        plain = modal_basis(
            preset,
            n_modes=n_modes,
            with_road=with_road,
            centrifugal_speed=centrifugal_speed,
            method=method,
            use_cache=use_cache,
        )
        t0 = time.perf_counter()
        fe = build_model(preset)
        inflated = solve_inflation(fe)
        state = (
            solve_spinning(fe, speed=centrifugal_speed, inflated=inflated)
            if centrifugal_speed
            else inflated
        )
        top = SPIN_TOP_KMH / KMH_PER_M_S / tread_radius(fe.coords, fe.tread_nodes)
        basis = with_certified_range(plain, fe, state, top_speed=top, steps=checks)
        info.update(plain.info)
        info["spinning"] = basis.info["spinning"]
        info["spinning_seconds"] = time.perf_counter() - t0
        return basis.arrays()

    def compute() -> dict:
        t0 = time.perf_counter()
        fe = build_model(preset)
        t1 = time.perf_counter()
        if deflection is None and load is None and not centrifugal_speed:
            state = solve_inflation(fe)
        elif deflection is None and load is None:
            state = solve_spinning(fe, speed=centrifugal_speed)
        else:
            state = solve_loaded(fe, deflection=deflection, load=load, speed=centrifugal_speed)
        t2 = time.perf_counter()
        basis = compute_modes(fe, state, n_modes=n_modes, method=method, with_road=with_road)
        if rate:
            road = None
            if basis.road is not None and basis.road.nodes.size:
                dofs = basis.dim * basis.road.nodes + 1
                road = sp.csr_matrix(
                    (basis.road.springs, (dofs, dofs)), shape=(basis.ndof, basis.ndof)
                )
            op = tangent_rate(fe, state, basis.shapes, road=road)
            basis = dataclasses.replace(
                basis,
                rotating=dataclasses.replace(basis.rotating, centrifugal=op),
                info=dict(basis.info),
            )
            basis.info["prestress_operator"] = "tangent rate"
        t3 = time.perf_counter()
        info.update(basis.info)
        info.update(
            assembly_seconds=t1 - t0,
            equilibrium_seconds=t2 - t1,
            newton_iterations=state.iterations,
            modes_seconds=t3 - t2,
        )
        return basis.arrays()

    build = compute_range if checks else compute
    arrays, hit = cached_arrays(key, build, use_cache=use_cache)
    try:
        basis = ModalBasis.from_arrays(arrays, info=info)
    except (KeyError, TypeError, ValueError) as exc:  # an entry of another layout: recompute
        log.warning("cached basis of %s has another layout (%s): recomputing", preset.name, exc)
        arrays, hit = cached_arrays(key, build, use_cache=False)
        if use_cache:
            store_entry(key, arrays)
        basis = ModalBasis.from_arrays(arrays, info=info)
    basis.info["cache_hit"] = hit
    basis.info.setdefault("dof", int(arrays["free_dofs"].size))
    log.info("modal basis of %s: %s", preset.name, "from cache" if hit else "computed")
    return basis


def spinning_states(
    model: str | RingPreset | TorusPreset,
    *,
    top_speed: float,
    n_modes: int = 40,
    pressure: float | None = None,
    deflection: float | None = None,
    load: float | None = None,
    method: str = "auto",
    use_cache: bool = True,
    progress: Callable[[float], None] | None = None,
) -> SpinningStates:
    """Bases about consistent spinning states from rest to ``top_speed`` (rad/s), certified.

    :func:`tyremodal.solver.rolling.spinning.spinning_ladder` on :func:`modal_basis` bases about the
    spinning state at each ladder speed (``centrifugal_speed=Ω``; loaded: the road and the
    centrifugal load of :func:`tyremodal.solver.static.equilibrium.solve_loaded` at that speed),
    each one cached on disk like any basis: a second call, or a ladder to a higher speed, recomputes
    only the states it has not seen. The rest state is the same entry as ``modal_basis(model,
    n_modes=...)``.

    Parameters
    ----------
    model : str or preset
    top_speed : float
        Highest |Ω| the states must cover (rad/s).
    n_modes, pressure, deflection, load, method, use_cache
        As for :func:`modal_basis` (the road springs stay out of the eigenproblem).
    progress : callable, optional
        ``progress(Ω)`` after each basis of the ladder (rad/s), kept or not (a GUI's child
        process reports it).

    Returns
    -------
    SpinningStates
        ``info["seconds"]``: wall time of the ladder, ``info["cpu_seconds"]``: its CPU time.
    """
    preset = load_preset(model) if isinstance(model, str) else model
    if pressure is not None:
        preset = preset.with_options(pressure=float(pressure))

    seen: dict[float, ModalBasis] = {}

    def basis_at(speed: float) -> ModalBasis:
        if speed in seen:
            return seen[speed]
        seen[speed] = modal_basis(
            preset,
            n_modes=n_modes,
            deflection=deflection,
            load=load,
            centrifugal_speed=float(speed),
            method=method,
            rate=True,
            use_cache=use_cache,
        ).elastic()
        if progress is not None:
            progress(float(speed))
        return seen[speed]

    t0, c0 = time.perf_counter(), time.process_time()
    rest = basis_at(0.0)
    radius = tread_radius(rest.coords, rest.tread_nodes)
    first = FIRST_STEP_KMH / KMH_PER_M_S / radius
    states = spinning_ladder(basis_at, top_speed=abs(float(top_speed)), first_step=first)
    states.info.update(seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0)
    log.info(
        "spinning states of %s: %d states up to %.4g rad/s",
        preset.name,
        states.speeds.size,
        states.top_speed,
    )
    return states
