"""The compiled step loop of :func:`tyremodal.solver.transient.stepping.simulate` (numba).

One call advances the stepped state z* over a chunk of steps,

    z*_{k+1} = e^{λΔt} ⊙ z*_k + (γ₀ − γ₁) ⊙ q_k + γ₁ ⊙ q_{k+1} + β ⊙ P r_k,

with the contact of each step solved consistently with that step: the free gap
g* = gap_k − Re(A_c z*), the active set A = {g > 0} and the residual of the springs outside the
linear system, r = k (max(g, 0) − s g), from (I + K_d D) r_a = K_d g*_a on the nodes a off their
static state (K_d = diag(k (1_A − s))), iterated until A is consistent with g = g* − D r. It is the
same algorithm as the numpy loop in :mod:`tyremodal.solver.transient.stepping` (which caches one
operator per active set instead of solving the small system per step); both give the same result to
round-off.

Complex vectors are passed as their interleaved (re, im) float views: z*, q and the outputs are
``complex128`` arrays seen as ``float64`` of twice the length, so nothing is copied.

Compiled on first use with ``cache=True``: the machine code is stored beside this file (or in
``NUMBA_CACHE_DIR``), so only the first call on a machine pays the compilation (seconds); later
processes load it (tens of ms, see ``benchmarks/transient.py``). Importing this module imports
numba (a few hundred ms), which :mod:`tyremodal.solver.transient.stepping` does only when a
simulation runs.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["step_chunk"]


@numba.njit(cache=True, fastmath=True, nogil=True)
def _contact(gstar, k, s, D, active, a_idx, kd, amat, ra, g):
    """Active-set contact of one step (see the module docstring). Writes g; returns na, the
    number of nodes off their static state (their indices in a_idx[:na], residual in ra[:na]).
    """
    nc = gstar.size
    for i in range(nc):
        active[i] = gstar[i] > 0.0
    na = 0
    for _ in range(50):
        na = 0
        for i in range(nc):
            d = k[i] * ((1.0 if active[i] else 0.0) - s[i])
            if d != 0.0:
                a_idx[na] = i
                kd[na] = d
                na += 1
        if na == 0:  # the static patch: r = 0
            for i in range(nc):
                g[i] = gstar[i]
            return 0
        # (I + K_d D_aa) r_a = K_d g*_a by Gaussian elimination with partial pivoting
        for p in range(na):
            ip = a_idx[p]
            for c in range(na):
                amat[p, c] = kd[p] * D[ip, a_idx[c]]
            amat[p, p] += 1.0
            ra[p] = kd[p] * gstar[ip]
        for c in range(na):
            piv = c
            big = abs(amat[c, c])
            for p in range(c + 1, na):
                if abs(amat[p, c]) > big:
                    big = abs(amat[p, c])
                    piv = p
            if piv != c:
                for j in range(na):
                    tmp = amat[c, j]
                    amat[c, j] = amat[piv, j]
                    amat[piv, j] = tmp
                tmp = ra[c]
                ra[c] = ra[piv]
                ra[piv] = tmp
            for p in range(c + 1, na):
                f = amat[p, c] / amat[c, c]
                for j in range(c, na):
                    amat[p, j] -= f * amat[c, j]
                ra[p] -= f * ra[c]
        for c in range(na - 1, -1, -1):
            acc = ra[c]
            for j in range(c + 1, na):
                acc -= amat[c, j] * ra[j]
            ra[c] = acc / amat[c, c]
        # g = g* − D_{:,a} r_a; done when the active set is the one g gives
        same = True
        for i in range(nc):
            acc = gstar[i]
            for p in range(na):
                acc -= D[i, a_idx[p]] * ra[p]
            g[i] = acc
            on = acc > 0.0
            if on != active[i]:
                same = False
                active[i] = on
        if same:
            break
    return na


@numba.njit(cache=True, fastmath=True, nogil=True)
def _free_gap(ac, zs, gap, gstar):
    """g* = gap − ac @ zs, four rows at a time (four independent sums sharing each load of zs:
    20 % faster than row by row)."""
    nc, nz2 = ac.shape
    c = 0
    while c + 4 <= nc:
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        r0, r1, r2, r3 = ac[c], ac[c + 1], ac[c + 2], ac[c + 3]
        for j in range(nz2):
            zj = zs[j]
            a0 += r0[j] * zj
            a1 += r1[j] * zj
            a2 += r2[j] * zj
            a3 += r3[j] * zj
        gstar[c] = gap[c] - a0
        gstar[c + 1] = gap[c + 1] - a1
        gstar[c + 2] = gap[c + 2] - a2
        gstar[c + 3] = gap[c + 3] - a3
        c += 4
    while c < nc:
        acc = 0.0
        for j in range(nz2):
            acc += ac[c, j] * zs[j]
        gstar[c] = gap[c] - acc
        c += 1


@numba.njit(cache=True, fastmath=True, nogil=True)
def step_chunk(
    k0,
    zs,
    pb,
    e,
    b0,
    g1,
    q,
    gap,
    ac,
    k,
    s,
    D,
    pbt,
    save_every,
    proj,
    proj_r,
    proj_f,
    zs_out,
    fc_out,
    r_out,
    y_out,
):
    """Advance z* over the steps k0 … k0 + n − 1 (n = ``gap.shape[0]``, or ``q.shape[0] − 1``).

    Parameters (complex arrays as interleaved (re, im) float64 views)
    ----------
    k0 : int
        Index of the first step of the chunk.
    zs : (2nz,)
        z*, updated in place.
    pb : (2nz,)
        β ⊙ P r of the previous step, updated in place.
    e, b0, g1 : (2nz,)
        e^{λΔt}, γ₀ − γ₁, γ₁.
    q : (n + 1, 2nz)
        Response-independent modal force q^e at the steps k0 − 1 … k0 + n − 1.
    gap : (n, nc)
        Gap under the road (m) at the steps of the chunk (nc = 0: no contact).
    ac : (nc, 2nz)
        Re(A_c z) = ac @ z as a real product on the interleaved view.
    k, s : (nc,)
        Road spring stiffness (N/m) and 1.0 where the spring is in the linear system.
    D : (nc, nc)
        One-step compliance of the candidate nodes (m/N).
    pbt : (nc, 2nz)
        Rows (β ⊙ P)ᵀ: the next step's modal force of a unit residual at each node.
    save_every : int
        Save at the steps k with k % save_every == 0, in rows k // save_every: z*, the contact
        force f = k max(g, 0) (N), the residual r = f − k s g (N) and the outputs
        y = proj z* + proj_r r + proj_f f.
    proj, proj_r, proj_f : (p, 2nz), (p, nc), (p, nc)
        Output rows (displacements, hub force), computed while the step's data are in cache.
    zs_out : (nsave, 2nz)
    fc_out, r_out : (nsave, nc)
    y_out : (nsave, p)
    """
    n = q.shape[0] - 1
    nz2 = zs.size
    nc = k.size
    gstar = np.empty(nc)
    g = np.empty(nc)
    active = np.empty(nc, dtype=np.bool_)
    a_idx = np.empty(nc, dtype=np.int64)
    kd = np.empty(nc)
    ra = np.empty(nc)
    amat = np.empty((nc, nc))
    # the complex vectors as complex (the same memory): the update vectorises without gathers
    zc = zs.view(np.complex128)
    pc = pb.view(np.complex128)
    ec = e.view(np.complex128)
    bc = b0.view(np.complex128)
    gc1 = g1.view(np.complex128)
    qc = q.view(np.complex128)
    nz = zc.size
    for i in range(n):
        for j in range(nz):
            zc[j] = ec[j] * zc[j] + (bc[j] * qc[i, j] + gc1[j] * qc[i + 1, j]) + pc[j]
        if nc:
            _free_gap(ac, zs, gap[i], gstar)
            na = _contact(gstar, k, s, D, active, a_idx, kd, amat, ra, g)
            for j in range(nz2):
                pb[j] = 0.0
            for p in range(na):
                row = pbt[a_idx[p]]
                rp = ra[p]
                for j in range(nz2):
                    pb[j] += rp * row[j]
        step = k0 + i
        if step % save_every == 0:
            r = step // save_every
            for j in range(nz2):
                zs_out[r, j] = zs[j]
            for c in range(nc):
                gc = g[c]
                f = k[c] * gc if gc > 0.0 else 0.0
                fc_out[r, c] = f
                r_out[r, c] = f - k[c] * s[c] * gc
            for c in range(proj.shape[0]):
                acc = 0.0
                row = proj[c]
                for j in range(nz2):
                    acc += row[j] * zs[j]
                for j in range(nc):
                    acc += proj_r[c, j] * r_out[r, j] + proj_f[c, j] * fc_out[r, j]
                y_out[r, c] = acc
