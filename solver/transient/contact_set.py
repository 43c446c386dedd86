"""One active-set contact solver for the modal static scheme and the transient's time steps.

Contact of nc candidate nodes with road springs k (N/m): the residual force
``r = k (max(g, 0) − s g)`` with the penetration ``g = g* − D r`` (m), g* the penetration with no
contact force and D (m/N) the compliance of the candidates. ``s`` flags the nodes whose springs
are already inside a linear system (the transient's static patch); with s = 0, r is the plain
contact force ``f = k max(g* − D f, 0)`` (the thesis's §5.7.1 scheme, D = H the modal
compliance).

For a set A of nodes in contact, r = K_d g with K_d = diag(k (1_A − s)), so
``(I + K_d D) r = K_d g*`` on the nodes where K_d ≠ 0; the set is updated from the new
penetration until it reproduces itself. The operator of each set is computed once and cached
(a transient's set changes only when a node enters or leaves the patch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ActiveSetContact", "ContactSolution", "solve_contact"]


@dataclass(frozen=True, eq=False)
class ContactSolution:
    """The converged (or last) iterate of :meth:`ActiveSetContact.solve`.

    Attributes
    ----------
    r : ndarray, shape (nc,)
        Residual contact force (N): the contact force where ``s`` = 0.
    g : ndarray, shape (nc,)
        Penetration (m), positive in contact.
    active : ndarray of bool, shape (nc,)
        Nodes in contact (g > 0).
    pr : ndarray or None
        ``P r`` (the rows ``P`` given to the solver), None when r = 0 or there are no rows.
    iterations : int
        Active-set iterations (1: the first guess held).
    converged : bool
        False when the set still changed after ``max_iter`` iterations.
    """

    r: np.ndarray
    g: np.ndarray
    active: np.ndarray
    pr: np.ndarray | None
    iterations: int
    converged: bool


class ActiveSetContact:
    """Active-set solver of ``r = k (max(g, 0) − s g), g = g* − D r`` (module docstring).

    Parameters
    ----------
    k : ndarray, shape (nc,)
        Road springs (N/m).
    D : ndarray, shape (nc, nc)
        Compliance of the candidates (m/N).
    static : ndarray of bool, shape (nc,), optional
        ``s``: the springs already inside the linear system (default none).
    rows : ndarray, shape (nz, nc), optional
        ``P``: rows applied to each set's residual (the transient's modal force of r).
    max_cache : int
        Most operators kept (one per active set).
    """

    def __init__(
        self,
        k: np.ndarray,
        D: np.ndarray,
        *,
        static: np.ndarray | None = None,
        rows: np.ndarray | None = None,
        max_cache: int = 4096,
    ):
        self.k, self.D, self.max_cache = k, D, max_cache
        self.s = np.zeros(k.size, dtype=bool) if static is None else static.astype(bool)
        self.P = np.zeros((0, k.size)) if rows is None else rows
        self.zero = np.zeros(k.size)
        self._operators: dict[bytes, tuple] = {}
        self._steps: dict[bytes, tuple] = {}
        self._s_key = self.s.tobytes()
        self._p_beta: np.ndarray | None = None

    def operator(self, active: np.ndarray) -> tuple:
        """(a, inv, D[:, a], P[:, a]) of an active set: the nodes a with K_d ≠ 0 and
        ``inv = (I + K_d D)_aa⁻¹ diag(K_d)_a``, so that r_a = inv g*_a."""
        key = active.tobytes()
        op = self._operators.get(key)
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
            if len(self._operators) < self.max_cache:
                self._operators[key] = op
        return op

    def solve(self, gstar: np.ndarray, *, max_iter: int = 50) -> ContactSolution:
        """The contact of penetrations ``gstar`` (m), starting from the set g* > 0.

        Parameters
        ----------
        gstar : ndarray, shape (nc,)
            Penetration with no residual force (m).
        max_iter : int
            Most active-set iterations; the solution says whether the set settled.
        """
        new = gstar > 0
        if not np.any(new ^ self.s):  # the static patch (or no contact), unchanged: r = 0
            return ContactSolution(self.zero, gstar, new, None, 1, True)
        active = new
        r, g, pr = self.zero, gstar, None
        for iterations in range(1, max_iter + 1):
            a, inv, d_a, p_a = self.operator(active)
            if a.size:
                ra = inv @ gstar[a]
                g = gstar - d_a @ ra
                r = np.zeros(self.k.size)
                r[a] = ra
                pr = p_a @ ra if p_a.shape[0] else None
            else:
                r, g, pr = self.zero, gstar, None
            new = g > 0
            if np.array_equal(new, active):
                return ContactSolution(r, g, active, pr, iterations, True)
            active = new
        return ContactSolution(r, g, active, pr, max_iter, False)

    def stepper(self, beta: np.ndarray) -> None:
        """Prepare :meth:`step` for a stepping loop: ``beta`` (nz,) weighs the modal force of a
        contact residual in the next step's state (see
        :func:`tyremodal.solver.transient.stepping.simulate`).
        """
        self._p_beta = beta[:, None] * self.P
        self._steps = {}

    def step(self, gstar: np.ndarray, *, max_iter: int = 50) -> tuple:
        """One time step's contact: (g, a, g*_a, op), with a = None when no node is off its
        static state (then r = 0 and g = g*). For a set a: r_a = op[1] @ g*_a and the next
        step's modal force β ⊙ P r = op[3] @ g*_a (:meth:`stepper` first).

        The same iteration as :meth:`solve` with each set's products folded into one matrix
        each: the hot path of the transient, where a set that holds over several steps costs one
        lookup.
        """
        active = gstar > 0
        key = active.tobytes()
        if key == self._s_key:
            return gstar, None, None, None
        for _ in range(max_iter):
            op = self._steps.get(key)
            if op is None:
                a, inv, d_a, _ = self.operator(active)
                # g = g* - D_a r_a and β P r with r_a = inv g*_a folded into one product each
                op = (a, inv, d_a @ inv, self._p_beta[:, a] @ inv)
                if len(self._steps) < self.max_cache:
                    self._steps[key] = op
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


def solve_contact(
    k: np.ndarray, gstar: np.ndarray, D: np.ndarray, active: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Contact forces f (N) with f = k max(g* − D f, 0), by active-set iteration.

    ``k`` (N/m) the road springs, ``gstar`` (m) the gaps with no contact force, ``D`` (m/N) the
    dense compliance of the candidate nodes; ``active`` (the previous step's set) is accepted
    for the callers' convenience, the iteration starts from g* > 0 as it always has. Returns the
    forces and the final active set.
    """
    del active  # the first guess is g* > 0 (unchanged behaviour)
    sol = ActiveSetContact(k, D).solve(gstar)
    return sol.r, sol.active
