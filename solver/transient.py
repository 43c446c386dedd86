"""Transient response of the rolling tyre on a road: exact discrete-time modal integration.

The reduced rotating model (:mod:`solver.rotating`) in first-order form, ẋ = A x + [0; F(t)], is
diagonalised once (A = V Λ V⁻¹) and stepped exactly in complex modal coordinates z = V⁻¹x with a
first-order hold on the generalised force:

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

Also here: the thesis's own approach as a baseline and cross-check, the same reduced equations
integrated by ``scipy.integrate.solve_ivp`` (RK45 as Matlab's ode45) with the contact force
evaluated explicitly inside the right-hand side, and ``atol`` scaled to the response size.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .excitation import PointForce
from .road import RoadProfile, flat, heights
from .rotating import RotatingModel, rotating_model
from .steady import steady_rolling_force
from .threads import one_blas_thread

__all__ = ["TransientResult", "rolling_radius", "simulate", "simulate_ivp", "spectrum"]


class Cancelled(RuntimeError):
    """The simulation was cancelled by its caller."""


@dataclass(frozen=True, eq=False)
class TransientResult:
    """Time histories of a transient simulation (SI units).

    Attributes
    ----------
    time : ndarray, (nt,)
        s.
    modal : ndarray, (nmodes, nt)
        Modal coordinates η (√kg·m).
    modal_velocity : ndarray, (nmodes, nt)
        η̇.
    displacement : ndarray, (nout, dim, nt)
        Dynamic displacement of the requested nodes from the static state (m).
    output_nodes : ndarray of int
    contact_nodes : ndarray of int
        Candidate contact nodes.
    contact_force : ndarray, (ncand, nt)
        Total (static + dynamic) contact force per candidate node (N).
    total_contact_force : ndarray, (nt,)
        N.
    patch_length : ndarray, (nt,)
        Contact length along the tread centre line (m).
    hub_force : ndarray, (dim, nt)
        Force of the tyre on the hub, static load included (N).
    speed : float
        Ω (rad/s).
    belt_speed : float
        v = Ω R (m/s), with R the rolling radius.
    rolling_radius : float
        R (m).
    dt : float
        Time step (s).
    steps : int
    wall_time : float
        s.
    road : str
        Road description.
    """

    time: np.ndarray
    modal: np.ndarray
    modal_velocity: np.ndarray
    displacement: np.ndarray
    output_nodes: np.ndarray
    contact_nodes: np.ndarray
    contact_force: np.ndarray
    total_contact_force: np.ndarray
    patch_length: np.ndarray
    hub_force: np.ndarray
    speed: float
    belt_speed: float
    rolling_radius: float
    dt: float
    steps: int
    wall_time: float
    road: str
    info: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The CLI's ``--json`` summary."""
        hub = self.hub_force[1] - self.hub_force[1].mean()
        return {
            "duration_s": float(self.time[-1] - self.time[0]),
            "steps": int(self.steps),
            "modes": int(self.modal.shape[0]),
            "max_contact_force_n": float(self.total_contact_force.max()),
            "mean_contact_force_n": float(self.total_contact_force.mean()),
            "rms_hub_force_n": float(np.sqrt(np.mean(hub**2))),
            "wall_time_s": float(self.wall_time),
        }


def spectrum(signal: np.ndarray, dt: float, *, method: str = "welch", nperseg: int | None = None):
    """One-sided spectrum of a sampled output: Welch PSD (units²/Hz) or FFT amplitude.

    Returns (frequencies in Hz, values).
    """
    from scipy.signal import welch

    x = np.asarray(signal, dtype=float)
    if method == "welch":
        return welch(x, fs=1.0 / dt, nperseg=nperseg or min(x.size, 4096))
    if method == "fft":
        amp = np.abs(np.fft.rfft(x)) * 2.0 / x.size
        return np.fft.rfftfreq(x.size, dt), amp
    raise ValueError(f"spectrum method {method!r} must be 'welch' or 'fft'")


def rolling_radius(rot_or_basis) -> float:
    """Effective rolling radius R_e = R − δ/3 (m) of a rotating model or a basis: R the tread
    radius, δ the static deflection."""
    b = getattr(rot_or_basis, "basis", rot_or_basis)
    r = float(np.mean(np.hypot(b.coords[b.tread_nodes, 0], b.coords[b.tread_nodes, 1])))
    return r - b.deflection / 3.0


def _foh(lam: np.ndarray, dt: float):
    x = lam * dt
    e = np.exp(x)
    small = np.abs(x) < 1e-4
    g0 = np.where(small, dt * (1 + x / 2 + x**2 / 6), (e - 1) / np.where(small, 1, lam))
    g1 = np.where(
        small, dt * (0.5 + x / 6 + x**2 / 24), (e - 1 - x) / np.where(small, 1, lam**2 * dt)
    )
    return e, g0, g1


def _candidates(basis, margin: float, road: RoadProfile | None):
    if basis.road_nodes is None or basis.road_nodes.size == 0 or road is None:
        return np.zeros(0, dtype=int)
    return np.flatnonzero(basis.road_penetration > -margin)


def solve_contact(
    k: np.ndarray, gstar: np.ndarray, D: np.ndarray, active: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Contact forces f (N) with f = k max(g* − D f, 0), by active-set iteration.

    ``k`` (N/m) the road springs, ``gstar`` (m) the gaps with no contact force, ``D`` (m/N) the
    dense compliance of the candidate nodes, ``active`` the first guess of the nodes in contact.
    Returns the forces and the final active set.
    """
    f, _, active = _ContactSolver(k, D).solve(gstar, active)
    return f, active


class _ContactSolver:
    """Per-step contact residual r = k (max(g, 0) − s g), g = g* − D r, by active sets.

    ``s`` flags the nodes whose springs k are already inside the linear system (the static
    patch); with s = 0 this is the plain contact force f = k max(g* − D f, 0). For a set A of
    nodes in contact, r = K_d g with K_d = diag(k (1_A − s)), so (I + K_d D) r = K_d g*. The
    operator of each set is computed once and cached (the set changes only when a node enters
    or leaves the patch); when A equals the static patch, r = 0 and nothing is solved.
    """

    def __init__(
        self,
        k: np.ndarray,
        D: np.ndarray,
        s: np.ndarray | None = None,
        P: np.ndarray | None = None,
        max_cache: int = 4096,
    ):
        self.k, self.D, self.cache, self.max_cache = k, D, {}, max_cache
        self.s = np.zeros(k.size, dtype=bool) if s is None else s.astype(bool)
        self.P = np.zeros((0, k.size)) if P is None else P
        self.zero = np.zeros(k.size)

    def _operator(self, active):
        key = active.tobytes()
        op = self.cache.get(key)
        if op is None:
            kd = self.k * (active.astype(float) - self.s)
            a = np.flatnonzero(kd)
            A = np.eye(a.size) + kd[a, None] * self.D[np.ix_(a, a)]
            # only the columns of the nodes off their static state are ever needed
            op = (
                a,
                np.linalg.solve(A, np.diag(kd[a])),
                np.ascontiguousarray(self.D[:, a]),
                self.P[:, a],
            )
            if len(self.cache) < self.max_cache:
                self.cache[key] = op
        return op

    def stepper(self, beta: np.ndarray):
        """Prepare :meth:`step` for the stepping loop: ``beta`` (nz,) weighs the modal force of
        a contact residual in the next step's state (see :func:`simulate`)."""
        self.s_key = self.s.tobytes()
        self.p_beta = beta[:, None] * self.P
        self.steps = {}

    def step(self, gstar):
        """One time step's contact: (g, a, g*_a, op), with a = None when no node is off its
        static state (then r = 0 and g = g*). For a set a: r_a = op[1] @ g*_a and the next
        step's modal force β ⊙ P r = op[3] @ g*_a.

        The hot path of :func:`simulate`: a set that holds over several steps costs one lookup.
        """
        active = gstar > 0
        key = active.tobytes()
        if key == self.s_key:
            return gstar, None, None, None
        for _ in range(50):
            op = self.steps.get(key)
            if op is None:
                a, inv, d_a, _ = self._operator(active)
                # g = g* - D_a r_a and β P r with r_a = inv g*_a folded into one product each
                op = (a, inv, d_a @ inv, self.p_beta[:, a] @ inv)
                if len(self.steps) < self.max_cache:
                    self.steps[key] = op
            a = op[0]
            if not a.size:
                return gstar, None, None, None
            ga = gstar[a]
            g = gstar - op[2] @ ga
            new_key = (g > 0).tobytes()
            if new_key == key:
                break
            key = new_key
            active = g > 0
        return g, a, ga, op

    def solve(self, gstar, active):
        """Returns (r, g, active)."""
        r, g, active, _ = self.solve_projected(gstar, active)
        return r, g, active

    def solve_projected(self, gstar, active):
        """Returns (r, g, active, P r) with P r None when r = 0."""
        new = gstar > 0
        if not np.any(new ^ self.s):  # the static patch, unchanged: nothing to solve
            return self.zero, gstar, new, None
        active = new
        r, g, pr = self.zero, gstar, None
        for _ in range(50):
            a, op, d_a, p_a = self._operator(active)
            if a.size:
                ra = op @ gstar[a]
                g = gstar - d_a @ ra
                r = np.zeros(self.k.size)
                r[a] = ra
                pr = p_a @ ra if p_a.shape[0] else None
            else:
                r, g, pr = self.zero, gstar, None
            new = g > 0
            if np.array_equal(new, active):
                return r, g, active, pr
            active = new
        return r, g, active, pr


def _stepping_operators(rot: RotatingModel, lin: RotatingModel, phi_c: np.ndarray, dt: float):
    """The discrete-time operators of :func:`simulate` for one model, candidate set and step
    (cached on the model by the caller)."""
    m = rot.nmodes
    with one_blas_thread():
        lam, V, Vinv = lin.diagonalise()
    # a real system's modes come in conjugate pairs: step one of each and double its real part
    # (exact, half the work); with real eigenvalues (overdamped modes) keep them all
    upper = np.flatnonzero(lam.imag > 0)
    lower = np.flatnonzero(lam.imag < 0)
    paired = upper.size == lower.size and upper.size * 2 == lam.size
    keep = upper if paired else np.arange(lam.size)
    twice = 2.0 if paired else 1.0
    lam = lam[keep]
    V1 = twice * V[:m, keep]
    V2 = twice * V[m:, keep]
    W2 = Vinv[keep, m:]
    E, g0, g1 = _foh(lam, dt)
    f_roll = steady_rolling_force(rot)
    Pc = W2 @ phi_c.T  # (nz, nc)
    Ac = phi_c @ V1  # (nc, nz)
    v12 = np.vstack([V1, V2])
    v_ri = np.empty((2 * m, 2 * lam.size))  # Re(v12 z) = v_ri @ (interleaved re, im of z)
    v_ri[:, 0::2] = v12.real
    v_ri[:, 1::2] = -v12.imag
    ac_ri = np.empty((phi_c.shape[0], 2 * lam.size))
    ac_ri[:, 0::2] = Ac.real
    ac_ri[:, 1::2] = -Ac.imag
    return {
        "v_ri": v_ri,
        "v_g1p": np.real(v12 @ (g1[:, None] * Pc)),
        "ac_ri": ac_ri,
        "nz": lam.size,
        "E": E,
        "g0": g0,
        "g1": g1,
        "V1": V1,
        "V2": V2,
        "W2": W2,
        "Vinv": Vinv[keep],
        "Pc": Pc,
        "Ac": Ac,
        "D": np.real(Ac @ (g1[:, None] * Pc)),
        "f_roll": f_roll,
        "q_static": W2 @ f_roll,  # the rolling static deformation
        "pct_ri": np.ascontiguousarray(Pc.T).view(float),  # (nc, 2nz): re, im, re, im, …
    }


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
        ``progress(fraction)`` about every 2 % of the run.
    cancel : callable, optional
        Returns True to stop; raises :class:`Cancelled`.
    """
    if rot.extra_stiffness is not None and np.any(rot.extra_stiffness):
        raise ValueError(
            "the rotating model already contains road springs (extra_stiffness): the transient "
            "adds the nonlinear road itself, build the model without them"
        )
    b = rot.basis
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} s must be > 0")
    fmax = float(b.frequencies_hz.max())
    if road is None and b.load > 0:
        road = flat()
    if not contact:
        road = None
    del fmax  # the linear part is exact at any step: no stability or resolution limit from it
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
    t0 = time.perf_counter()
    m = rot.nmodes
    phi = b.shapes
    dim = b.dim
    radius = rolling_radius(rot)
    v_belt = rot.speed * radius
    cand = _candidates(b, margin, road)
    nodes_c = b.road_nodes[cand] if cand.size else np.zeros(0, dtype=int)
    k_c = b.road_bed[cand] if cand.size else np.zeros(0)
    gap0 = b.road_penetration[cand] if cand.size else np.zeros(0)
    static_on = gap0 > 0
    f_static = k_c * np.maximum(gap0, 0.0)
    x_c = b.coords[nodes_c, 0] if cand.size else np.zeros(0)
    phi_c = phi[dim * nodes_c + 1] if cand.size else np.zeros((0, m))
    k_lin = k_c * static_on
    # the static patch's road springs go into the linear system, integrated exactly; only the
    # nodes that leave or join the patch are left to the per-step contact solve
    lin = rot
    if np.any(static_on):  # cached on the model: repeated runs at this speed reuse it
        key = ("transient-linear", cand.tobytes())
        lin = rot._cache.get(key)
        if lin is None:
            k_road = phi_c.T @ (k_lin[:, None] * phi_c)
            lin = rotating_model(b, rot.speed, damping=rot.damping, extra_stiffness=k_road)
            rot._cache[key] = lin
    key = ("transient-ops", cand.tobytes(), dt)
    ops = rot._cache.get(key)
    if ops is None:
        ops = _stepping_operators(rot, lin, phi_c, dt)
        rot._cache[key] = ops
    nz, E, g0, g1 = ops["nz"], ops["E"], ops["g0"], ops["g1"]
    W2, Vinv = ops["W2"], ops["Vinv"]
    Pc, Ac, D, q_static, pct_ri = ops["Pc"], ops["Ac"], ops["D"], ops["q_static"], ops["pct_ri"]
    f_roll = ops["f_roll"]
    on_line = np.isin(nodes_c, b.tread_nodes)
    seg = b.road_area[cand] if cand.size and b.road_area is not None else np.zeros(cand.size)

    centre = int(
        b.tread_nodes[np.argmin(np.abs(np.angle(np.exp(1j * (b.tread_beta + np.pi / 2)))))]
    )
    outs = np.unique(np.concatenate([[centre], np.asarray(output_nodes, dtype=int)]))
    out_dofs = (dim * outs[:, None] + np.arange(dim)).ravel()
    phi_o = phi[out_dofs]

    space = [f for f in forces if f.fixed_to == "space"]
    moving = [f for f in forces if f.fixed_to == "material"]
    p_space = [W2 @ (phi.T @ f.distribution(b, 0.0, rot.speed)) for f in space]

    def forcing(ts):
        """All that does not depend on the response, for many steps at once: the gaps under
        the road, and the generalised force (rolling load, road on the linear springs, forces)."""
        if cand.size and road is not None:
            r_ch = heights(road, x_c, ts, v_belt)
            gap_ch = gap0[None, :] + r_ch
            # a real product on the interleaved (re, im) view of P_cᵀ: no complex upcast
            q_ch = q_static[None, :] + ((k_lin[None, :] * r_ch) @ pct_ri).view(complex)
        else:
            gap_ch = np.broadcast_to(gap0, (ts.size, cand.size))
            q_ch = np.broadcast_to(q_static, (ts.size, nz)).copy()
        for f, p in zip(space, p_space, strict=True):
            q_ch = q_ch + np.array([f.signal(t) for t in ts])[:, None] * p[None, :]
        for f in moving:
            q_ch = q_ch + np.array(
                [(W2 @ (phi.T @ f.distribution(b, t, rot.speed))) * f.signal(t) for t in ts]
            )
        return gap_ch, q_ch

    z = np.zeros(nz, dtype=complex)
    if initial_modal is not None or initial_velocity is not None:
        x0 = np.concatenate(
            [
                np.zeros(m) if initial_modal is None else np.asarray(initial_modal, float),
                np.zeros(m) if initial_velocity is None else np.asarray(initial_velocity, float),
            ]
        )
        z = Vinv @ x0
    nsave = nsteps // save_every + 1
    zs_out = np.empty((nsave, nz), dtype=complex)  # a row per saved step: contiguous writes
    g_out = np.empty((nsave, cand.size))
    solver = _ContactSolver(k_c, D, static_on, Pc)

    # start: the road as it is at t = 0 (explicit, no step taken yet)
    gap_start, q_start = forcing(np.zeros(1))
    g = gap_start[0] - np.real(Ac @ z) if cand.size else np.zeros(0)
    r = k_c * (np.maximum(g, 0.0) - static_on * g)  # the springs not in the linear system
    q = q_start[0] + (Pc @ r if cand.size else 0.0)
    g_out[0] = g
    b0 = g0 - g1
    # The state stepped is z* = z - γ₁ P r (z before this step's contact residual r): then
    #   z*_{k+1} = e^{λΔt} z*_k + u_k + β P r_k,  u_k = (γ₀-γ₁) q^e_k + γ₁ q^e_{k+1},
    #   β = e^{λΔt} γ₁ + γ₀ - γ₁,
    # with q^e the response-independent force, computed for a whole chunk at once; and the
    # contact's free gap g* = gap - Re(A_c z*). z itself is rebuilt for the saved steps only.
    beta = E * g1 + b0
    solver.stepper(beta)
    zs = z.copy()
    pb = None  # β P r of the previous step
    if cand.size and np.any(r):
        zs = z - g1 * (Pc @ r)
        pb = beta * (Pc @ r)
        q = q - Pc @ r
    zs_out[0] = zs  # z* of the start (z = z* + γ₁ P r is rebuilt below)
    ac_ri = ops["ac_ri"]  # Re(A_c z*) as one real product on the interleaved view of z*
    zs_real = zs.view(float)  # (zs is updated in place from here on)
    has_contact = cand.size > 0
    step = solver.step
    report = max(min(nsteps // 50, 1000), 1)  # progress and cancel checks
    chunk = 256  # steps per block of response-independent terms (cache-sized)
    t_loop = time.perf_counter()
    with one_blas_thread():  # small dense steps: BLAS threads only thrash
        for c0 in range(1, nsteps + 1, chunk):
            c1 = min(c0 + chunk, nsteps + 1)
            gap_ch, q_ch = forcing(np.arange(c0, c1) * dt)
            q_prev = np.vstack([q[None, :], q_ch[:-1]])
            u_ch = b0[None, :] * q_prev + g1[None, :] * q_ch
            for i, k in enumerate(range(c0, c1)):
                zs *= E
                zs += u_ch[i]
                if pb is not None:
                    zs += pb
                if has_contact:
                    gstar = ac_ri @ zs_real
                    np.subtract(gap_ch[i], gstar, out=gstar)
                    g, a, ga, op = step(gstar)
                    pb = None if a is None else op[3] @ ga
                if k % save_every == 0:
                    j = k // save_every
                    zs_out[j] = zs
                    if cand.size:
                        g_out[j] = g
                if k % report == 0:
                    if progress is not None:
                        progress(k / nsteps)
                    if cancel is not None and cancel():
                        raise Cancelled(f"simulation cancelled at t = {k * dt:.4g} s")
            q = q_ch[-1]
    t_loop = time.perf_counter() - t_loop
    t_out = np.arange(nsave) * (save_every * dt)
    fc_out = (k_c[None, :] * np.maximum(g_out, 0.0)).T
    # the residual of the springs outside the linear system, r = k (max(g, 0) - s g)
    r_out = fc_out.T - (k_c * static_on)[None, :] * g_out
    # [η; η̇] = Re([V1; V2] z) with z = z* + γ₁ P r, as real products on the interleaved
    # (re, im) view of the saved z*
    # (large products: BLAS threads pay here)
    x_out = zs_out.view(float) @ ops["v_ri"].T
    if cand.size:
        x_out += r_out @ ops["v_g1p"].T
    eta_out, etad_out = x_out[:, :m].T, x_out[:, m:].T
    patch_out = ((fc_out > 0) & on_line[:, None]).T @ seg if cand.size else np.zeros(nsave)
    wall = time.perf_counter() - t0
    disp = (phi_o @ eta_out).reshape(outs.size, dim, nsave)
    hub = _hub_history(rot, eta_out, etad_out, t_out, fc_out, phi_c, f_static, f_roll)
    return TransientResult(
        time=t_out,
        modal=eta_out,
        modal_velocity=etad_out,
        displacement=disp,
        output_nodes=outs,
        contact_nodes=nodes_c,
        contact_force=fc_out,
        total_contact_force=fc_out.sum(axis=0),
        patch_length=patch_out,
        hub_force=hub,
        speed=rot.speed,
        belt_speed=v_belt,
        rolling_radius=radius,
        dt=dt,
        steps=nsteps,
        wall_time=wall,
        road=road.name if road is not None else "none",
        info={"candidates": int(cand.size), "centre_node": centre, "stepping_seconds": t_loop},
    )


def _hub_history(rot, eta, etad, t, fc, phi_c, f_static, f_roll):
    """Hub force: the basis's hub rows on η, η̇, η̈ plus the static load."""
    b = rot.basis
    dim = b.dim
    static = np.zeros(dim)
    static[1] = b.load
    if b.hub is None:
        return np.repeat(static[:, None], t.size, axis=1)
    # η̈ = −K̃η − C̃η̇ + Φ_cᵀ(f_c − f_c0) (point forces are left out of the hub's inertia term)
    forcing = f_roll[:, None] + (phi_c.T @ (fc - f_static[:, None]) if fc.size else 0.0)
    k_h, m_h, b_h, w_h = b.hub
    om = rot.speed
    # m_h η̈ without forming η̈ (dim rows instead of nmodes)
    k_eff = k_h - om**2 * w_h - m_h @ rot.stiffness
    c_eff = 2 * om * b_h - m_h @ rot.damping_matrix
    dyn = k_eff @ eta + c_eff @ etad + m_h @ forcing
    return dyn + static[:, None]


def simulate_ivp(
    rot: RotatingModel,
    *,
    duration: float,
    road: RoadProfile | None = None,
    forces: Sequence[PointForce] = (),
    contact: bool = True,
    margin: float = 0.01,
    t_eval: np.ndarray | None = None,
    rtol: float = 1e-6,
    atol: float | None = None,
    response_scale: float | None = None,
    method: str = "RK45",
):
    """The thesis's approach: the same reduced equations through ``solve_ivp`` (RK45 ≈ ode45).

    The contact force is evaluated inside the right-hand side from the current state (explicit,
    compression only), as in the thesis's ``con_force.m``. ``atol`` defaults to ``rtol`` times
    ``response_scale`` (the expected modal amplitude; default from the static load): the
    default absolute tolerance of 1e-6 is far too loose for modal coordinates of order 1e-4.

    Returns the ``scipy.integrate`` solution object (``.t``, ``.y`` = [η; η̇]).
    """
    from scipy.integrate import solve_ivp

    b = rot.basis
    m = rot.nmodes
    dim = b.dim
    if road is None and b.load > 0:
        road = flat()
    if not contact:
        road = None
    v_belt = rot.speed * rolling_radius(rot)
    cand = _candidates(b, margin, road)
    nodes_c = b.road_nodes[cand] if cand.size else np.zeros(0, dtype=int)
    k_c = b.road_bed[cand] if cand.size else np.zeros(0)
    gap0 = b.road_penetration[cand] if cand.size else np.zeros(0)
    f_static = k_c * np.maximum(gap0, 0.0)
    x_c = b.coords[nodes_c, 0] if cand.size else np.zeros(0)
    phi_c = b.shapes[dim * nodes_c + 1] if cand.size else np.zeros((0, m))
    K, C = rot.stiffness, rot.damping_matrix
    dist = [(f, b.shapes.T @ f.distribution(b, 0.0, rot.speed)) for f in forces]
    f_steady = steady_rolling_force(rot)

    def rhs(t, y):
        eta, etad = y[:m], y[m:]
        force = f_steady.copy()
        if cand.size:
            g = gap0 - phi_c @ eta
            if road is not None:
                g = g + road.height(x_c, t, v_belt)
            force += phi_c.T @ (k_c * np.maximum(g, 0.0) - f_static)
        for f, p in dist:
            pp = p if f.fixed_to == "space" else b.shapes.T @ f.distribution(b, t, rot.speed)
            force += pp * f.signal(t)
        return np.concatenate([etad, force - K @ eta - C @ etad])

    if atol is None:
        scale = response_scale
        if scale is None:
            lam = np.diag(K).clip(min=1e-12)
            scale = max(float(np.abs(phi_c.T @ f_static / lam).max()) if cand.size else 0.0, 1e-12)
        atol = rtol * scale
    t_end = duration if t_eval is None else max(duration, float(np.max(t_eval)))
    return solve_ivp(
        rhs, (0.0, t_end), np.zeros(2 * m), method=method, rtol=rtol, atol=atol, t_eval=t_eval
    )
