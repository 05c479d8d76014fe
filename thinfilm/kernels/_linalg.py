"""Compiled linear algebra of the film's linearly implicit steps: B = I - gh J.

The film does not depend on the solute, so the z block of B is block lower triangular in
(w, m): `factor` takes the LU factors of its two pentadiagonal diagonal blocks, and
`solve` is block forward substitution. `factor_bordered` and `bordered_solve` add the
rank-one part of the rescaled evaporation (Sherman-Morrison), the contact radius and
volume with the line speed's coupling to the cells (reduced to a 2x2 system after the
cells' solve) for the whole state [z, R, V, E, D], and give each solve's result back the
liquid and solute sums of its right-hand side, which B keeps exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._layout import KL, KU


@njit(cache=True)
def factor(band, gh, lu_film, lu_solute):
    """LU factors of the diagonal blocks of B = I - gh J_zz; False if a pivot is too small.

    The film does not depend on the solute, so B is block lower triangular in (w, m): a
    pentadiagonal film block (lu_film, rows 2 + i - k) and a pentadiagonal solute block
    (lu_solute, rows 2 + i - k: the limited slope of the upwind cell reaches two cells),
    each factored without pivoting. The solute block is an upwind-biased transport
    operator, diagonally dominant but for the slope's terms; the film block is I plus a
    fourth-order diffusion, whose pivots stay near its diagonal; a pivot below 1e-10 of
    its row is reported so that the caller can shorten the step.
    """
    nz = band.shape[1]
    n = (nz + 1) // 2
    lu_film[:, :] = 0.0
    lu_solute[:, :] = 0.0
    for i in range(n):
        for k in range(max(0, i - 2), min(n, i + 3)):
            value = -gh * band[KU + 2 * i - 2 * k, 2 * k]
            if i == k:
                value += 1.0
            lu_film[2 + i - k, k] = value
    for i in range(n - 1):
        for k in range(max(0, i - 2), min(n - 1, i + 3)):
            value = -gh * band[KU + 2 * i - 2 * k, 2 * k + 1]
            if i == k:
                value += 1.0
            lu_solute[2 + i - k, k] = value
    if not _lu_inplace(lu_film, n, 2, 2):
        return False
    return _lu_inplace(lu_solute, n - 1, 2, 2)


@njit(cache=True)
def factor_bordered(band, gh, lu_film, lu_solute, rank_u, rank_v, col_radius, col_volume, pinned, bu, b_r, b_v, w, m):
    """`factor`, then the pieces of the bordered solve (`bordered_solve`): bu = B^-1 gh u,
    and b_r = M^-1 dfz/dR and b_v = M^-1 dfz/dV (not for a pinned line), M = B - gh u v^T
    the whole z block (Sherman-Morrison); returns whether the factorisation succeeded and
    the Sherman-Morrison denominator 1 - v^T bu."""
    if not factor(band, gh, lu_film, lu_solute):
        return False, 1.0
    nz = band.shape[1]
    for i in range(nz):
        b_r[i] = gh * rank_u[i]
    _solve_into(band, gh, lu_film, lu_solute, b_r, bu, w, m)
    denominator = 1.0
    for i in range(nz):
        denominator -= rank_v[i] * bu[i]
    if not pinned:
        _solve_into(band, gh, lu_film, lu_solute, col_radius, b_r, w, m)
        _solve_into(band, gh, lu_film, lu_solute, col_volume, b_v, w, m)
        _sherman_morrison(b_r, bu, rank_v, denominator)
        _sherman_morrison(b_v, bu, rank_v, denominator)
    return True, denominator


@njit(cache=True)
def _sherman_morrison(x, bu, rank_v, denominator):
    """x <- M^-1 r from x = B^-1 r, M = B - gh u v^T: x + bu (v^T x) / (1 - v^T bu)."""
    dot = 0.0
    for i in range(x.shape[0]):
        dot += rank_v[i] * x[i]
    scale = dot / denominator
    for i in range(x.shape[0]):
        x[i] += bu[i] * scale


@njit(cache=True)
def _lu_inplace(a, n, kl, ku):
    for k in range(n - 1):
        pivot = a[ku, k]
        scale = 0.0
        for j in range(k, min(n, k + ku + 1)):
            scale = max(scale, abs(a[ku + k - j, j]))
        if not abs(pivot) > 1e-10 * scale:
            return False
        for i in range(k + 1, min(n, k + kl + 1)):
            factor_ = a[ku + i - k, k] / pivot
            a[ku + i - k, k] = factor_
            for j in range(k + 1, min(n, k + ku + 1)):
                a[ku + i - j, j] -= factor_ * a[ku + k - j, j]
    return abs(a[ku, n - 1]) > 0.0


@njit(cache=True)
def _lu_solve(a, n, kl, ku, x):
    for k in range(n):
        for i in range(k + 1, min(n, k + kl + 1)):
            x[i] -= a[ku + i - k, k] * x[k]
    for k in range(n - 1, -1, -1):
        value = x[k]
        for j in range(k + 1, min(n, k + ku + 1)):
            value -= a[ku + k - j, j] * x[j]
        x[k] = value / a[ku, k]


@njit(cache=True)
def solve(band, gh, lu_film, lu_solute, rhs, out):
    """out = B^-1 rhs for the z block (block forward substitution: film, then solute)."""
    n = (band.shape[1] + 1) // 2
    _solve_into(band, gh, lu_film, lu_solute, rhs, out, np.empty(n), np.empty(n - 1))


@njit(cache=True)
def bordered_solve(
    band, gh, lu_film, lu_solute, r, bu, b_radius, b_volume, rank_v, sm_denominator,
    rv_a, rv_b, rv_c, speed_row, speed_reply, row_deposit, dep_dradius, dep_dvolume, pinned, out, w, m,
):  # fmt: skip
    """out = (I - gh J)^-1 r for the whole state [z, R, V, E, D] (`thinfilm.film_system`).

    The cells first: x = M^-1 r_z (M the z block with the rank-one part -gh u v^T of the
    rescaled evaporation, by Sherman-Morrison: bu = B^-1 gh u). The line speed S reads the
    cells through the film-measured angle, dS/dz = g, and the cells read S through the
    grid motion, dfz/dS = dfz/dV / (dS/dV) (V enters the cells only through S): with
    sigma = g . z, the unknowns z, sigma, R, V close on a 3x3 system that `FilmSystem.factor`
    reduces to the 2x2 one of R and V, [[rv_a, rv_b], [rv_c, 1]], whose R row has the
    right-hand side r_R + gh speed_row . x (speed_row = g / (1 - gh g . M^-1 dfz/dS)).
    Then sigma = speed_row . x + gh (dR reply_r + dV reply_v) (``speed_reply``: reply_r,
    reply_v and 1 / (dS/dV)), and the cells add gh (dR b_radius + dV b_volume + sigma
    b_volume / (dS/dV)), b_radius and b_volume = M^-1 dfz/dR, M^-1 dfz/dV; D, which reads
    the speed through the deposit the faces carry, likewise. E and D are passive integrals.
    """
    nz = band.shape[1]
    _solve_into(band, gh, lu_film, lu_solute, r, out, w, m)
    _sherman_morrison(out[:nz], bu, rank_v, sm_denominator)
    seen = 0.0  # speed_row . x
    if not pinned:
        for i in range(nz):
            seen += speed_row[i] * out[i]
    d_r = (r[nz] + gh * seen - rv_b * r[nz + 1]) / (rv_a - rv_b * rv_c)
    d_v = r[nz + 1] - rv_c * d_r
    speed_part = 0.0  # sigma / (dS/dV): what the cells and D read of the speed beyond R and V
    if not pinned:
        reply_r, reply_v, inverse_ds_dv = speed_reply[0], speed_reply[1], speed_reply[2]
        sigma = seen + gh * (d_r * reply_r + d_v * reply_v)
        speed_part = sigma * inverse_ds_dv
        for i in range(nz):
            out[i] += gh * (d_r * b_radius[i] + (d_v + speed_part) * b_volume[i])
    deposit = 0.0
    for i in range(nz):
        deposit += row_deposit[i] * out[i]
    out[nz] = d_r
    out[nz + 1] = d_v
    out[nz + 2] = r[nz + 2] + gh * d_r
    out[nz + 3] = r[nz + 3] + gh * (deposit + dep_dradius * d_r + dep_dvolume * (d_v + speed_part))
    _restore_invariant(r, out, 0, nz + 2)
    _restore_invariant(r, out, 1, nz + 3)


@njit(cache=True)
def _restore_invariant(r, out, first, total_index):
    """Give back to out the conserved sum of r: the liquid (cells w, first = 0, with E)
    or the solute (cells m, first = 1, with D).

    Every column of J sums to zero over the cells and E (liquid) or D (solute): the face
    fluxes enter two cells with opposite signs, the evaporation is rescaled to R, the
    deposit goes to D. So B = I - gh J keeps these sums, e^T B^-1 r = e^T r, in exact
    arithmetic; the banded LU solve keeps them only to its backward error, eps |gh J| |out|,
    which grows like n^4 with the film's stiffest rate (measured on the pinned drop at
    k_ev = 1e-3: solute drift 1.6e-9 at n_cells = 400, 5e-8 at 1600). The defect, at the
    solve's round-off, is taken back from the cells in proportion to |out_i|, the size
    of each component's own round-off."""
    nz = total_index - 2 - first
    wanted = r[total_index]
    have = out[total_index]
    weight = 0.0
    for i in range(first, nz, 2):
        wanted += r[i]
        have += out[i]
        weight += abs(out[i])
    if weight > 0.0:
        scale = (have - wanted) / weight
        for i in range(first, nz, 2):
            out[i] -= scale * abs(out[i])


@njit(cache=True)
def _solve_into(band, gh, lu_film, lu_solute, rhs, out, w, m):
    nz = band.shape[1]
    n = (nz + 1) // 2
    for i in range(n):
        w[i] = rhs[2 * i]
    _lu_solve(lu_film, n, 2, 2, w)
    for i in range(n - 1):
        value = rhs[2 * i + 1]
        # + gh J_mw w: solute rows depend on the film cells within KL/KU of the band
        row = 2 * i + 1
        for col in range(max(0, row - KL), min(nz, row + KU + 1)):
            if col % 2 == 0:
                value += gh * band[KU + row - col, col] * w[col // 2]
        m[i] = value
    _lu_solve(lu_solute, n - 1, 2, 2, m)
    for i in range(n):
        out[2 * i] = w[i]
    for i in range(n - 1):
        out[2 * i + 1] = m[i]
