"""Transient response of the rolling tyre on a road: exact discrete-time modal integration.

The reduced rotating model (:mod:`tyremodal.solver.rolling.rotating`) in first-order form, ẋ = A x +
[0; F(t)], is diagonalised once (A = V Λ V⁻¹) and stepped exactly in complex modal coordinates z =
V⁻¹x with a first-order hold on the generalised force:

    z_{k+1} = e^{λΔt} z_k + γ₀ q_k + γ₁ (q_{k+1} − q_k),   q = (V⁻¹)₂ F,
    γ₀ = (e^{λΔt} − 1)/λ,   γ₁ = (e^{λΔt} − 1 − λΔt)/(λ²Δt).

Road contact: Winkler springs k_j at candidate tread nodes near the patch (preselected by their
static gap, thesis recommendation), compression only. The force F contains the *change* of the
contact force from the static state the basis is about, ``Φ_cᵀ (f_c(t) − f_c0)``: the road springs
are not in the basis, so they are counted once. The springs of the static patch are linear as
long as their nodes stay in contact, so they join the linear system (K̃ + Φ_cᵀK_AΦ_c, stepped
exactly) and only the residual r = k(max(g, 0) − s g) of nodes that leave or join the patch
remains nonlinear. Because z_{k+1} depends on r_{k+1} only through γ₁, the contact displacement
is ``u_c = u_c* + D r`` with the small one-step compliance D, and each step solves its contact
consistently with that step's response by an active-set iteration (thesis recommendation 4)
instead of lagging it one step.

What depends on neither the road nor the duration (the discrete-time operators, the output
projections, the hub rows) is a :class:`TransientOperators`, built once per rotating model,
candidate set and step (:func:`transient_operators`, memoised on the model). The step loop is
compiled (:mod:`tyremodal.solver.transient.kernel`, numba) with this module's numpy loop as the
fallback (same result to round-off); the displacements and the hub force are projected inside the
loop, and η, η̇ of all modes are built from the saved state only when asked for
(:class:`ModalHistory`). Every product runs with BLAS at one thread.

Modules: the result (:mod:`.result`), the operators (:mod:`.operators`), this module's run
(plan, forcing, state, outputs, the step loops) and, in :mod:`.ivp`, the thesis's own
approach as a baseline and cross-check (``scipy.integrate.solve_ivp``). The public names of
all four are importable from here.
"""

from __future__ import annotations

import functools
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..rolling.rotating import RotatingModel
from ..rolling.speed import rolling_radius_of
from ..rolling.stability import StabilityReport, check_stable
from ..threads import one_blas_thread
from .contact_set import ActiveSetContact
from .excitation import PointForce
from .ivp import simulate_ivp
from .operators import TransientOperators, contact_candidates, transient_operators
from .result import ModalHistory, TransientResult, spectrum
from .road_profiles import RoadProfile, flat, heights

__all__ = [
    "ModalHistory",
    "TransientOperators",
    "TransientResult",
    "simulate",
    "simulate_ivp",
    "spectrum",
    "transient_operators",
]


class Cancelled(RuntimeError):
    """The simulation was cancelled by its caller."""


def _one_blas_thread(fn):
    """Run ``fn`` with BLAS at one thread: every product of a simulation is small or skinny,
    and BLAS threads that wait on a busy core (then spin) slowed short runs 5-6x."""

    @functools.wraps(fn)
    def call(*args, **kwargs):
        with one_blas_thread():
            return fn(*args, **kwargs)

    return call


@_one_blas_thread
def simulate(
    rot: RotatingModel,
    *,
    duration: float,
    dt: float | None = None,
    road: RoadProfile | None = None,
    forces: Sequence[PointForce] = (),
    output_nodes: Sequence[int] = (),
    contact: bool = True,
    margin: float = 0.01,
    save_every: int | None = None,
    initial_modal: np.ndarray | None = None,
    initial_velocity: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
    cancel: Callable[[], bool] | None = None,
    allow_unstable: bool = False,
) -> TransientResult:
    """Transient of the rotating reduced model with road contact and point forces.

    Parameters
    ----------
    rot : RotatingModel
        The reduced model at speed Ω (without road springs in its stiffness: the contact here is
        the nonlinear road itself).
    duration : float
        Simulated time (s).
    dt : float, optional
        Time step (s), default 1e-4 s. The linear part (including the static patch's road
        springs) is exact at any step; the error is second order, from nodes entering and leaving
        the patch within a step: halving 1e-4 s changes contact forces by < 0.1 % of their
        dynamic peak on a sine road (tests/test_transient.py).
    road : RoadProfile, optional
        Road under the tyre (default flat when the basis is loaded, none otherwise).
    forces : sequence of PointForce
        External point forces.
    output_nodes : sequence of int
        Nodes whose displacement is returned (the contact-patch centre is always added).
    contact : bool
        Include the road contact.
    margin : float
        Candidate contact nodes are those with static gap below ``margin`` (m).
    save_every : int, optional
        Keep every n-th step (default: a 10 kHz output rate, or every step if dt is longer).
    initial_modal, initial_velocity : ndarray, optional
        Initial η, η̇ (default rest at the static state).
    progress : callable, optional
        ``progress(fraction)`` about every 2 % of the run (after each block of steps, at
        least 128 of them).
    cancel : callable, optional
        Returns True to stop; raises :class:`Cancelled` (polled with ``progress``).
    allow_unstable : bool
        Run even when the stepped linear system (the model plus the static patch's road
        springs) is unstable at Ω; by default that raises
        :class:`tyremodal.solver.rolling.stability.UnstableSpeedError` before any stepping (its free
        response grows as e^{max Re λ t}: a result the model cannot stand behind).

    Notes
    -----
    The set-up of a model, candidate set and step (:func:`transient_operators`) is paid by the
    first call only. ``TYREMODAL_NUMBA`` chooses the step loop (``info["kernel"]``): ``auto``
    (default), ``1`` compiled, ``0`` numpy; see :func:`_kernel`.
    """
    t0 = time.perf_counter()
    plan = _plan(
        rot,
        duration=duration,
        dt=dt,
        road=road,
        contact=contact,
        margin=margin,
        save_every=save_every,
        output_nodes=output_nodes,
        allow_unstable=allow_unstable,
    )
    forcing = _Forcing(rot, plan, forces)
    state = _initial_state(rot, plan, forcing, initial_modal, initial_velocity)
    out = _Outputs(rot, plan, state)
    kernel = _kernel(plan.nsteps)  # the compiled loop, or None for the numpy loop
    compiled = kernel is not None
    t_loop = time.perf_counter()
    _step_all(plan, forcing, state, out, kernel or _numpy_kernel(plan.ops), progress, cancel)
    t_loop = time.perf_counter() - t_loop
    return _result(rot, plan, out, wall=time.perf_counter() - t0, t_loop=t_loop, compiled=compiled)


@dataclass(frozen=True, eq=False)
class _Plan:
    """What one run of :func:`simulate` steps: its validated options, the contact candidates
    and their :class:`TransientOperators`, and the output nodes."""

    dt: float
    nsteps: int
    save_every: int
    road: RoadProfile | None
    ops: TransientOperators
    stability: StabilityReport | None
    radius: float
    v_belt: float
    centre: int
    outs: np.ndarray
    out_dofs: np.ndarray

    @property
    def nsave(self) -> int:
        return self.nsteps // self.save_every + 1


def _plan(
    rot: RotatingModel,
    *,
    duration: float,
    dt: float | None,
    road: RoadProfile | None,
    contact: bool,
    margin: float,
    save_every: int | None,
    output_nodes: Sequence[int],
    allow_unstable: bool,
) -> _Plan:
    """Set-up of :func:`simulate`: validation, candidates, operators, output nodes."""
    if rot.extra_stiffness is not None and np.any(rot.extra_stiffness):
        raise ValueError(
            "the rotating model already contains road springs (extra_stiffness): the transient "
            "adds the nonlinear road itself, build the model without them"
        )
    b = rot.basis
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} s must be > 0")
    if road is None and b.load > 0:
        road = flat()
    if not contact:
        road = None
    # the linear part is exact at any step: no stability or resolution limit from it
    dt = float(dt) if dt is not None else 1e-4
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} s must be > 0")
    nsteps = int(np.ceil(duration / dt - 1e-9))
    if nsteps > 20_000_000:
        raise ValueError(f"{nsteps} steps is too many: raise dt or shorten the duration")
    if save_every is None:
        save_every = max(1, round(1e-4 / dt))
    if save_every < 1:
        raise ValueError(f"save_every = {save_every} must be >= 1")
    radius = rolling_radius_of(rot)
    ops = transient_operators(rot, candidates=contact_candidates(b, margin, road), dt=dt)
    stability = check_stable(ops.system, allow_unstable=allow_unstable)
    centre = int(
        b.tread_nodes[np.argmin(np.abs(np.angle(np.exp(1j * (b.tread_beta + np.pi / 2)))))]
    )
    outs = np.unique(np.concatenate([[centre], np.asarray(output_nodes, dtype=int)]))
    return _Plan(
        dt=dt,
        nsteps=nsteps,
        save_every=save_every,
        road=road,
        ops=ops,
        stability=stability,
        radius=radius,
        v_belt=rot.speed * radius,
        centre=centre,
        outs=outs,
        out_dofs=(b.dim * outs[:, None] + np.arange(b.dim)).ravel(),
    )


class _Forcing:
    """All that does not depend on the response, for many steps at once (:meth:`__call__`)."""

    def __init__(self, rot: RotatingModel, plan: _Plan, forces: Sequence[PointForce]):
        ops = plan.ops
        self.rot, self.plan = rot, plan
        self.space = [f for f in forces if f.fixed_to == "space"]
        self.moving = [f for f in forces if f.fixed_to == "material"]
        b = rot.basis
        self.p_space = [
            ops.W2 @ (b.shapes.T @ f.distribution(b, 0.0, rot.speed)) for f in self.space
        ]
        self.k_road = ops.stiffness[ops.lin]

    def __call__(self, ts: np.ndarray, q_ch: np.ndarray) -> np.ndarray:
        """The gaps under the road (len(ts), nc); writes the generalised force (rolling load,
        road on the linear springs, forces) into ``q_ch`` (len(ts), nz)."""
        ops, road, rot = self.plan.ops, self.plan.road, self.rot
        b = rot.basis
        nc = ops.candidates.size
        if nc and road is not None:
            r_ch = heights(road, ops.x, ts, self.plan.v_belt)
            gap_ch = np.ascontiguousarray(ops.gap0[None, :] + r_ch)
            # the road under the static patch's springs, as a real product on the interleaved
            # (re, im) view of P_cᵀ: no complex upcast
            np.matmul(self.k_road[None, :] * r_ch[:, ops.lin], ops.pct_lin_ri, out=q_ch.view(float))
            q_ch += ops.q_static[None, :]
        else:
            gap_ch = np.ascontiguousarray(np.broadcast_to(ops.gap0, (ts.size, nc)))
            q_ch[:] = ops.q_static[None, :]
        for f, p in zip(self.space, self.p_space, strict=True):
            q_ch += np.array([f.signal(t) for t in ts])[:, None] * p[None, :]
        for f in self.moving:
            q_ch += np.array(
                [
                    (ops.W2 @ (b.shapes.T @ f.distribution(b, t, rot.speed))) * f.signal(t)
                    for t in ts
                ]
            )
        return gap_ch


@dataclass(eq=False)
class _State:
    """The stepped state of :func:`simulate` (updated in place by the loop).

    The state stepped is z* = z − γ₁ P r (z before this step's contact residual r): then
    z*_{k+1} = e^{λΔt} z*_k + u_k + β P r_k, u_k = (γ₀−γ₁) q^e_k + γ₁ q^e_{k+1},
    β = e^{λΔt} γ₁ + γ₀ − γ₁, with q^e the response-independent force, computed for a whole
    chunk at once; and the contact's free gap g* = gap − Re(A_c z*). z itself is rebuilt for
    the saved steps only.
    """

    zs: np.ndarray  # z*, complex (nz,)
    pb: np.ndarray  # β P r of the previous step, complex (nz,)
    q: np.ndarray  # q^e of the last step taken, complex (nz,)
    g: np.ndarray  # the start's gaps (nc,)


def _initial_state(rot, plan: _Plan, forcing: _Forcing, initial_modal, initial_velocity):
    """The start: the road as it is at t = 0 (explicit, no step taken yet)."""
    ops, m = plan.ops, rot.nmodes
    nc = ops.candidates.size
    z = np.zeros(ops.nz, dtype=complex)
    if initial_modal is not None or initial_velocity is not None:
        x0 = np.concatenate(
            [
                np.zeros(m) if initial_modal is None else np.asarray(initial_modal, float),
                np.zeros(m) if initial_velocity is None else np.asarray(initial_velocity, float),
            ]
        )
        z = ops.Vinv @ x0
    q_start = np.empty((1, ops.nz), dtype=complex)
    gap_start = forcing(np.zeros(1), q_start)
    g = gap_start[0] - ops.ac_ri @ z.view(float) if nc else np.zeros(0)
    # the springs not in the linear system
    r = ops.stiffness * (np.maximum(g, 0.0) - ops.static_on * g)
    zs = z.copy()
    pb = np.zeros(ops.nz, dtype=complex)
    if nc and np.any(r):
        zs = z - ops.gamma1 * (ops.Pc @ r)
        pb = ops.beta * (ops.Pc @ r)
    return _State(zs=zs, pb=pb, q=q_start[0], g=g)


class _Outputs:
    """The saved rows of a run: z* (from which η, η̇ are rebuilt), the contact force and
    residual, and the output rows (node displacements and hub force) projected on z*."""

    def __init__(self, rot: RotatingModel, plan: _Plan, state: _State):
        ops, nsave = plan.ops, plan.nsave
        nc, m = ops.candidates.size, rot.nmodes
        self.zs = np.empty((nsave, ops.nz), dtype=complex)  # a row per saved step
        self.fc = np.empty((nsave, nc))  # contact force (N)
        self.r = np.empty((nsave, nc))  # residual of the springs outside the linear system (N)
        self.zs[0] = state.zs  # z* of the start (z = z* + γ₁ P r is rebuilt below)
        self.s_f = ops.static_on.astype(float)
        # outputs as rows on z*, projected by the loop at the saved steps: the displacement of
        # the output nodes and the hub force; η and η̇ of all modes only when asked for (lazily)
        phi_o = rot.basis.shapes[plan.out_dofs]
        v_o = np.hstack([phi_o, np.zeros((plan.out_dofs.size, m))])
        self.proj = np.ascontiguousarray(np.vstack([v_o @ ops.v_ri, ops.hub_z]))
        self.proj_r = np.ascontiguousarray(np.vstack([v_o @ ops.v_g1p, ops.hub_r]))
        self.proj_f = np.ascontiguousarray(
            np.vstack([np.zeros((plan.out_dofs.size, nc)), ops.hub_f])
        )
        self.y = np.empty((nsave, self.proj.shape[0]))
        self.zs_ri = self.zs.view(float)
        _save_rows(slice(0, 1), state.g[None, :], ops.stiffness, *self.rows())

    def rows(self) -> tuple:
        """The kernel's output arguments after k and s."""
        return (self.s_f, self.proj, self.proj_r, self.proj_f, self.zs_ri, self.fc, self.r, self.y)


def _step_all(
    plan: _Plan, forcing: _Forcing, state: _State, out: _Outputs, kernel, progress, cancel
):
    """The loop of :func:`simulate`: the steps in blocks of response-independent terms, each
    block one kernel call, with progress and cancel checks between blocks."""
    nsteps, dt = plan.nsteps, plan.dt
    report = max(min(nsteps // 50, 1000), 1)  # progress and cancel checks
    chunk = max(report, 128)  # steps per block of response-independent terms (cache-sized)
    q_ch = np.empty((chunk + 1, plan.ops.nz), dtype=complex)
    for c0 in range(1, nsteps + 1, chunk):
        c1 = min(c0 + chunk, nsteps + 1)
        _step_block(plan, forcing, state, out, kernel, q_ch, c0, c1)
        if progress is not None:
            progress((c1 - 1) / nsteps)
        if cancel is not None and cancel():
            raise Cancelled(f"simulation cancelled at t = {(c1 - 1) * dt:.4g} s")


def _step_block(plan, forcing, state, out, kernel, q_ch, c0: int, c1: int) -> None:
    """Steps c0 … c1 − 1: their forcing, then the kernel (updates ``state`` and ``out``)."""
    ops, n = plan.ops, c1 - c0
    q_ch[0] = state.q
    gap_ch = forcing(np.arange(c0, c1) * plan.dt, q_ch[1 : n + 1])
    s_f, proj, proj_r, proj_f, zs_out_ri, fc_out, r_out, y_out = out.rows()
    kernel(
        c0,
        state.zs.view(float),
        state.pb.view(float),
        ops.E.view(float),
        ops.b0.view(float),
        ops.gamma1.view(float),
        q_ch[: n + 1].view(float),
        gap_ch,
        ops.ac_ri,
        ops.stiffness,
        s_f,
        ops.D,
        ops.pbt_ri,
        plan.save_every,
        proj,
        proj_r,
        proj_f,
        zs_out_ri,
        fc_out,
        r_out,
        y_out,
    )
    state.q = q_ch[n].copy()


def _result(rot, plan: _Plan, out: _Outputs, *, wall: float, t_loop: float, compiled: bool):
    """The :class:`TransientResult` of a finished run."""
    ops, nsave, dim = plan.ops, plan.nsave, rot.basis.dim
    nc = ops.candidates.size
    t_out = np.arange(nsave) * (plan.save_every * plan.dt)
    patch_out = (out.fc > 0) @ (ops.on_line * ops.segment) if nc else np.zeros(nsave)
    ndo = plan.out_dofs.size
    disp = np.ascontiguousarray(out.y[:, :ndo].T).reshape(plan.outs.size, dim, nsave)
    hub = out.y[:, ndo:].T + ops.hub_0[:, None]
    fc_out = out.fc.T  # (nc, nsave)
    return TransientResult(
        time=t_out,
        history=ModalHistory(out.zs_ri, out.r, ops.v_ri, ops.v_g1p),
        displacement=disp,
        output_nodes=plan.outs,
        contact_nodes=ops.nodes,
        contact_force=fc_out,
        total_contact_force=fc_out.sum(axis=0),
        patch_length=patch_out,
        hub_force=hub,
        speed=rot.speed,
        belt_speed=plan.v_belt,
        rolling_radius=plan.radius,
        dt=plan.dt,
        steps=plan.nsteps,
        wall_time=wall,
        road=plan.road.name if plan.road is not None else "none",
        info={
            "candidates": int(nc),
            "centre_node": plan.centre,
            "stepping_seconds": t_loop,
            "kernel": "numba" if compiled else "numpy",
        },
        stability=plan.stability,
    )


JIT_MIN_STEPS = 40_000
"""Runs of at least this many steps load the compiled loop in a process that has not loaded
numba yet: importing numba and loading its cached machine code cost 0.45-0.6 s CPU once per
process, and the numpy loop costs 12-13 µs per step more than the compiled one (200 modes,
benchmarks/transient.py): the break-even is near 40 000 steps."""


def _kernel(nsteps: int):
    """The compiled step loop (:func:`tyremodal.solver.transient.kernel.step_chunk`), or None for
    the numpy loop. ``TYREMODAL_NUMBA`` chooses: ``1`` compiled whenever numba is installed, ``0``
    numpy, ``auto`` (default) compiled once numba is loaded in this process or for runs of at
    least :data:`JIT_MIN_STEPS` steps (so that a short command-line run does not pay for it)."""
    mode = os.environ.get("TYREMODAL_NUMBA", "auto").strip().lower()
    if mode not in ("0", "1", "auto"):
        raise ValueError(f"TYREMODAL_NUMBA = {mode!r} must be 0, 1 or auto")
    if mode == "0":
        return None
    if mode == "auto" and "numba" not in sys.modules and nsteps < JIT_MIN_STEPS:
        return None
    try:
        from .kernel import step_chunk
    except ImportError:  # numba not installed: the numpy loop
        return None
    return step_chunk


def _numpy_kernel(ops: TransientOperators):
    """The step loop in numpy, with :func:`tyremodal.solver.transient.kernel.step_chunk`'s
    arguments: used without numba. Each active set's contact operator is computed once per call and
    cached (the set changes only when a node enters or leaves the patch)."""
    solver = ActiveSetContact(ops.stiffness, ops.D, static=ops.static_on, rows=ops.Pc)
    solver.stepper(ops.beta)
    E, b0, g1 = ops.E, ops.b0, ops.gamma1
    ac_ri, step = ops.ac_ri, solver.step
    nc = ops.stiffness.size

    def run(k0, zs_ri, pb_ri, e, b0_, g1_, q_ri, gap, ac, k, s, D, pbt, save_every, *out):
        proj, proj_r, proj_f, zs_out = out[:4]
        zs, pb = zs_ri.view(complex), pb_ri.view(complex)
        q = q_ri.view(complex)
        u = b0[None, :] * q[:-1] + g1[None, :] * q[1:]
        g = np.zeros(nc)
        rows, gaps = [], []
        for i in range(u.shape[0]):
            zs *= E
            zs += u[i]
            zs += pb
            if nc:
                gstar = ac_ri @ zs_ri
                np.subtract(gap[i], gstar, out=gstar)
                g, a, ga, op = step(gstar)
                if a is None:
                    pb[:] = 0.0
                else:
                    pb[:] = op[3] @ ga
            kk = k0 + i
            if kk % save_every == 0:
                j = kk // save_every
                zs_out[j] = zs_ri
                rows.append(j)
                gaps.append(g)
        if rows:
            g_rows = np.array(gaps).reshape(len(rows), nc)
            _save_rows(np.array(rows), g_rows, k, s, proj, proj_r, proj_f, zs_out, *out[4:])

    return run


def _save_rows(rows, g, k, s, proj, proj_r, proj_f, zs_out, fc_out, r_out, y_out):
    """The saved outputs of the steps in ``rows`` from their gaps g (len(rows), nc), as
    :func:`tyremodal.solver.transient.kernel.step_chunk` computes them: f = k max(g, 0),
    r = f − k s g, y = proj z* + proj_r r + proj_f f."""
    f = k[None, :] * np.maximum(g, 0.0)
    r = f - (k * s)[None, :] * g
    fc_out[rows] = f
    r_out[rows] = r
    y_out[rows] = zs_out[rows] @ proj.T + r @ proj_r.T + f @ proj_f.T
