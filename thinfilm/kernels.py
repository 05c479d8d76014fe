"""Compiled kernels: the right-hand side of the film and its Jacobian, assembled face by face.

Both are written from the face fluxes: the volume flux Phi_j and the solute flux Psi_j of
face j enter the two cells it separates with opposite signs, and so do their derivatives.
The column sums of the Jacobian over the cells therefore vanish to round-off, which is what
keeps the linearly implicit integrator conservative (`thinfilm.integrator`).

State layout inside the kernels: ``z = [w_0, m_0, w_1, m_1, ..., m_{n-2}, w_{n-1}]``
(cell volumes in V0 and solute masses, interleaved so that the Jacobian is banded with
KL = 5 sub- and KU = 4 super-diagonals), then R, V, E, D.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

KL = 5
KU = 4
BAND_ROWS = KL + KU + 1


@njit(cache=True)
def _taper(x):
    """C^2 smooth step and its derivative on [0, 1]."""
    if x <= 0.0:
        return 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0
    value = x * x * x * (10.0 + x * (6.0 * x - 15.0))
    slope = 30.0 * x * x * (1.0 - x) * (1.0 - x)
    return value, slope


@njit(cache=True)
def _dry_fraction(inner, outer, level):
    """Fraction of a cell, its height linear from `inner` to `outer` across it, where the
    height is below `level`; and its derivatives in inner and outer."""
    if inner <= level and outer <= level:
        return 1.0, 0.0, 0.0
    if inner >= level and outer >= level:
        return 0.0, 0.0, 0.0
    span = inner - outer
    square = span * span
    if inner > level:  # the outer part is dry
        return (level - outer) / span, -(level - outer) / square, (level - inner) / square
    # the inner part is dry
    return (level - inner) / -span, (level - outer) / square, -(level - inner) / square


@njit(cache=True)
def _van_leer(a, b):
    """van Leer's limited slope 2ab/(a+b) of two one-sided differences (0 unless they have
    the same sign), and its derivatives in a and b."""
    if not a * b > 0.0:
        return 0.0, 0.0, 0.0
    total = a + b
    return 2.0 * a * b / total, 2.0 * b * b / (total * total), 2.0 * a * a / (total * total)


@njit(cache=True)
def evaluate(
    z, radius, speed, dspeed_dradius, dspeed_dvolume,
    xi, xi_face, dxi, cell_factor, mobility, v0, flux_weight, cutoff, diffusion, dry_rate,
    want_jac, f, band, col_radius, col_volume, rank_u, rank_v, row_deposit, phi_out, deposit_out, dry,
):  # fmt: skip
    """Fill f (length 2n+2: z part, then dR, dV, dE, dD) and, if want_jac, the Jacobian.

    Parameters are in the units of `thinfilm.film`: radius (R0), speed = dR/dt (R0/tau_ev)
    with its derivatives with respect to R and V, cell_factor_i = V0/(2 pi a_i) so that
    h_i = w_i cell_factor_i / R^2, mobility = gamma/(3 eta), diffusion = 1/Pe.

    Jacobian pieces: ``band[KU + i - j, j] = df_i/dz_j`` for the banded z block without
    the rank-one part of the evaporation rescaling, which is ``rank_u rank_v^T``;
    col_radius, col_volume are df_z/dR, df_z/dV; row_deposit is dD'/dz, and its R and V
    derivatives are returned as a pair. phi_out receives the face volume fluxes Phi_j.

    Deposition: solute is left on the substrate where the film is thinner than the
    cut-off, the drying edge of the drop (there it no longer evaporates and hardly flows,
    mobility h^3). Each cell's dry fraction f_i (returned in `dry`) is the part of it
    where the film, linear between the face heights, is thinner than the cut-off. The
    solute a face carries into a cell is left at that face in the cell's dry fraction (all
    of it into the line cell), and the solute a cell holds is laid down at the rate
    dry_rate * f_i (the dry edge overtaking it as the drop thins; dry_rate = 100 J/cutoff,
    `thinfilm.film.DRY_DEPOSIT_RATE`); rates at the faces, then the cells, go to
    deposit_out. As the grid is refined this converges to one sharp rule, whatever the
    number of cells across the tapered band: solute is deposited where it enters, or is
    overtaken by, film thinner than the cut-off. (The rule before multiplied a smooth
    fraction 1 - T(h/cutoff) at every face, so the finer the grid, the more faces took
    their share, and the deposit did not converge.) f_i is continuous in the heights, so
    the right-hand side is too.
    """
    n = xi.shape[0]
    nz = 2 * n - 1
    r2 = radius * radius
    h = np.empty(n)
    for i in range(n):
        h[i] = z[2 * i] * cell_factor[i] / r2
    conc = np.zeros(n)
    for i in range(n - 1):
        conc[i] = z[2 * i + 1] / z[2 * i]
    # van Leer's limited slope of the concentration in each solute cell, and its
    # derivatives in the differences to the inner (a) and outer (b) neighbour; zero in the
    # centre cell (its mirror image is itself) and in the last solute cell (the line cell
    # holds no solute)
    slope = np.zeros(n)
    slope_a = np.zeros(n)
    slope_b = np.zeros(n)
    for i in range(1, n - 2):
        slope[i], slope_a[i], slope_b[i] = _van_leer(conc[i] - conc[i - 1], conc[i + 1] - conc[i])
    # dry fraction of each cell between its face heights (the centre's face height is the
    # centre cell's, the line's 0), and its derivatives in h_{i-1}, h_i, h_{i+1}
    dry[:] = 0.0
    dry_dh = np.zeros((n, 3))
    if cutoff > 0.0:
        for i in range(n):
            inner = h[0] if i == 0 else 0.5 * (h[i - 1] + h[i])
            outer = 0.0 if i == n - 1 else 0.5 * (h[i] + h[i + 1])
            dry[i], d_inner, d_outer = _dry_fraction(inner, outer, cutoff)
            if i == 0:
                dry_dh[i, 1] += d_inner
            else:
                dry_dh[i, 0] += 0.5 * d_inner
                dry_dh[i, 1] += 0.5 * d_inner
            if i < n - 1:
                dry_dh[i, 1] += 0.5 * d_outer
                dry_dh[i, 2] += 0.5 * d_outer
    # K_i = R^2 kappa_i as a tridiagonal operator on h, with h = 0 at the line (ghost -h)
    kap = np.empty(n)
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    d2 = dxi * dxi
    for i in range(n):
        c = 1.0 / (xi[i] * d2)
        if i > 0:
            lower[i] = xi_face[i] * c
        if i < n - 1:
            upper[i] = xi_face[i + 1] * c
            diag[i] = -(xi_face[i + 1] + xi_face[i]) * c
        else:
            diag[i] = -(2.0 * xi_face[i + 1] + xi_face[i]) * c
        value = diag[i] * h[i]
        if i > 0:
            value += lower[i] * h[i - 1]
        if i < n - 1:
            value += upper[i] * h[i + 1]
        kap[i] = value

    for k in range(f.shape[0]):
        f[k] = 0.0
    if want_jac:
        band[:, :] = 0.0
        col_radius[:] = 0.0
        col_volume[:] = 0.0
        rank_u[:] = 0.0
        rank_v[:] = 0.0
        row_deposit[:] = 0.0
    dep_dradius = 0.0
    dep_dvolume = 0.0

    prefactor = 2.0 * math.pi * radius / v0
    flux_scale = mobility / (r2 * radius * dxi)
    phi_out[0] = 0.0
    phi_out[n] = 0.0
    for k in range(2 * n + 1):
        deposit_out[k] = 0.0
    dadv_dz = np.zeros(8)
    dphi_dh = np.zeros(4)  # derivatives with respect to h_{j-2}, h_{j-1}, h_j, h_{j+1}
    dpsi_dz = np.zeros(8)  # with respect to z[2j-4 .. 2j+3]
    dgrad = np.zeros(4)
    for j in range(1, n):
        hf = 0.5 * (h[j - 1] + h[j])
        grad = kap[j] - kap[j - 1]
        q = flux_scale * hf * hf * hf * grad
        xf = xi_face[j]
        # the grid-motion flux carries the face height, but never more than twice the
        # donor cell's (the cell it leaves, inner for a receding line): a cell emptied by
        # a fast line over a thin film then stops draining instead of going negative
        # (measured: theta_R = 0.08, k_ev = 1e-3 failed at V = 0.17 without it); on a
        # smooth film the donor is never below half the face height, so nothing changes
        donor = j - 1 if speed < 0.0 else j
        h_grid = hf
        dgrid_donor = 0.0
        if 2.0 * h[donor] < hf:
            h_grid = 2.0 * h[donor]
            dgrid_donor = 2.0
        phi = prefactor * xf * (q - xf * speed * h_grid)
        phi_out[j] = phi
        # the solute flux carries the upwind cell's concentration reconstructed at the face
        # (second order where the concentration is smooth, first order at its extrema)
        up = j - 1 if phi > 0.0 else j
        side = 0.5 if phi > 0.0 else -0.5
        c_up = conc[up] + side * slope[up]
        psi = phi * c_up
        # the fraction of the advected solute left on the substrate at this face: the dry
        # fraction of the cell it flows into (all of it into the line cell)
        receiver = j if phi > 0.0 else j - 1
        direction = 1.0 if phi > 0.0 else -1.0
        left = 0.0
        if j == n - 1 and phi > 0.0:
            left = 1.0
        elif cutoff > 0.0:
            left = dry[receiver]
        psi_adv = psi
        deposit = direction * left * psi_adv
        deposit_out[j] = deposit
        diff_coef = 0.0
        dc = 0.0
        if diffusion > 0.0 and j < n - 1:
            diff_coef = 2.0 * math.pi * diffusion * xf / (v0 * dxi)
            dc = conc[j] - conc[j - 1]
            psi -= diff_coef * hf * dc
        # scatter the fluxes
        f[2 * j] += phi
        f[2 * (j - 1)] -= phi
        f[2 * (j - 1) + 1] -= psi
        if j < n - 1:
            f[2 * j + 1] += psi
        if receiver < n - 1:
            f[2 * receiver + 1] -= deposit
        f[nz + 3] += deposit
        if not want_jac:
            continue
        # d phi / d h_k, k = j-2 .. j+1:  grad = K_j - K_{j-1}
        dgrad[:] = 0.0
        # K_j depends on h_{j-1}, h_j, h_{j+1}; K_{j-1} on h_{j-2}, h_{j-1}, h_j
        dgrad[1] += lower[j]
        dgrad[2] += diag[j]
        dgrad[3] += upper[j]
        dgrad[0] -= lower[j - 1]
        dgrad[1] -= diag[j - 1]
        dgrad[2] -= upper[j - 1]
        a_donor = 1 if donor == j - 1 else 2
        for a in range(4):
            dq = flux_scale * hf * hf * hf * dgrad[a]
            if a == 1 or a == 2:
                dq += flux_scale * 1.5 * hf * hf * grad
                if dgrid_donor == 0.0:
                    dh_grid = 0.5
                else:
                    dh_grid = dgrid_donor if a == a_donor else 0.0
                dphi_dh[a] = prefactor * xf * (dq - dh_grid * xf * speed)
            else:
                dphi_dh[a] = prefactor * xf * dq
        dphi_dspeed = -prefactor * xf * xf * h_grid
        # R at fixed h and speed: prefactor ~ R, flux_scale ~ R^-3
        dphi_dradius = (phi - 3.0 * prefactor * xf * q) / radius
        for a in range(4):
            k = j - 2 + a
            if 0 <= k < n:
                dphi_dradius += dphi_dh[a] * (-2.0 * h[k] / radius)
        dphi_dradius += dphi_dspeed * dspeed_dradius
        dphi_dvolume = dphi_dspeed * dspeed_dvolume
        # solute flux derivatives, columns z[2j-4 .. 2j+3]
        for b in range(8):
            dpsi_dz[b] = 0.0
        for a in range(4):
            k = j - 2 + a
            if 0 <= k < n:
                dpsi_dz[2 * a] = c_up * dphi_dh[a] * cell_factor[k] / r2
        dpsi_dradius = c_up * dphi_dradius
        dpsi_dvolume = c_up * dphi_dvolume
        if up < n - 1:
            # d c_face / d c_k for k = up - 1, up, up + 1 (the slope's stencil)
            for k, dface in (
                (up - 1, -side * slope_a[up]),
                (up, 1.0 + side * (slope_a[up] - slope_b[up])),
                (up + 1, side * slope_b[up]),
            ):
                if dface == 0.0 or k < 0 or k >= n - 1:
                    continue
                b_w = 2 * (k - (j - 2))
                dpsi_dz[b_w] += -phi * dface * conc[k] / z[2 * k]
                dpsi_dz[b_w + 1] += phi * dface / z[2 * k]
        # the deposit's derivatives: direction (left * d psi_adv + psi_adv * d left)
        for b in range(8):
            dadv_dz[b] = direction * left * dpsi_dz[b]
        ddep_dradius = direction * left * dpsi_dradius
        ddep_dvolume = direction * left * dpsi_dvolume
        if left != 1.0 and cutoff > 0.0 and psi_adv != 0.0:
            for a in range(3):
                k = receiver - 1 + a
                if 0 <= k < n and dry_dh[receiver, a] != 0.0:
                    dleft = direction * psi_adv * dry_dh[receiver, a]
                    dadv_dz[2 * (k - (j - 2))] += dleft * cell_factor[k] / r2
                    ddep_dradius += dleft * (-2.0 * h[k] / radius)
        if diff_coef > 0.0:
            # psi_d = -diff_coef hf (c_j - c_{j-1})
            for k, sign in ((j - 1, -1.0), (j, 1.0)):
                b_w = 2 * (k - (j - 2))
                dh = -diff_coef * 0.5 * dc
                dpsi_dz[b_w] += dh * cell_factor[k] / r2
                dpsi_dradius += dh * (-2.0 * h[k] / radius)
                dcoef = -diff_coef * hf * sign
                dpsi_dz[b_w] += dcoef * (-conc[k] / z[2 * k])
                dpsi_dz[b_w + 1] += dcoef / z[2 * k]
        # scatter: rows receiving +phi/-phi and +psi/-psi
        for a in range(4):
            k = j - 2 + a
            if not 0 <= k < n:
                continue
            col = 2 * k
            value = dphi_dh[a] * cell_factor[k] / r2
            band[KU + 2 * j - col, col] += value
            band[KU + 2 * (j - 1) - col, col] -= value
        col_radius[2 * j] += dphi_dradius
        col_radius[2 * (j - 1)] -= dphi_dradius
        col_volume[2 * j] += dphi_dvolume
        col_volume[2 * (j - 1)] -= dphi_dvolume
        for b in range(8):
            col = 2 * j - 4 + b
            if col < 0 or col >= nz or (dpsi_dz[b] == 0.0 and dadv_dz[b] == 0.0):
                continue
            band[KU + 2 * (j - 1) + 1 - col, col] -= dpsi_dz[b]
            if j < n - 1:
                band[KU + 2 * j + 1 - col, col] += dpsi_dz[b]
            if receiver < n - 1:
                band[KU + 2 * receiver + 1 - col, col] -= dadv_dz[b]
            row_deposit[col] += dadv_dz[b]
        col_radius[2 * (j - 1) + 1] -= dpsi_dradius
        col_volume[2 * (j - 1) + 1] -= dpsi_dvolume
        if j < n - 1:
            col_radius[2 * j + 1] += dpsi_dradius
            col_volume[2 * j + 1] += dpsi_dvolume
        if receiver < n - 1:
            col_radius[2 * receiver + 1] -= ddep_dradius
            col_volume[2 * receiver + 1] -= ddep_dvolume
        dep_dradius += ddep_dradius
        dep_dvolume += ddep_dvolume

    # the solute a cell holds in its dry fraction is laid down at the rate dry_rate f_i
    if cutoff > 0.0:
        for i in range(n - 1):
            if dry[i] == 0.0:
                continue
            row = 2 * i + 1
            rate = dry_rate * dry[i]
            sink = rate * z[row]
            f[row] -= sink
            f[nz + 3] += sink
            deposit_out[n + 1 + i] = sink
            if not want_jac:
                continue
            band[KU, row] -= rate
            row_deposit[row] += rate
            dsink_dradius = -sink / radius  # dry_rate ~ 1/R
            for a in range(3):
                k = i - 1 + a
                if 0 <= k < n and dry_dh[i, a] != 0.0:
                    dsink_dh = dry_rate * dry_dh[i, a] * z[row]
                    band[KU + row - 2 * k, 2 * k] -= dsink_dh * cell_factor[k] / r2
                    row_deposit[2 * k] += dsink_dh * cell_factor[k] / r2
                    dsink_dradius += dsink_dh * (-2.0 * h[k] / radius)
            col_radius[row] -= dsink_dradius
            dep_dradius += dsink_dradius

    # evaporation: e_i = R T_i / S, T_i = weight_i taper(h_i / cutoff), sum e_i = R exactly
    total = 0.0
    taper = np.ones(n)
    taper_slope = np.zeros(n)
    if cutoff > 0.0:
        for i in range(n):
            taper[i], taper_slope[i] = _taper(h[i] / cutoff)
    for i in range(n):
        total += flux_weight[i] * taper[i]
    if not total > 0.0:
        return False, 0.0, 0.0
    for i in range(n):
        e = radius * flux_weight[i] * taper[i] / total
        f[2 * i] -= e
        if want_jac and cutoff > 0.0:
            dT = flux_weight[i] * taper_slope[i] / cutoff  # dT_i/dh_i
            # de_i/dh_k = R dT_i/S delta_ik - (e_i/S) dT_k
            band[KU, 2 * i] -= radius * dT / total * cell_factor[i] / r2
            rank_u[2 * i] = e / total
            rank_v[2 * i] = dT * cell_factor[i] / r2
        if want_jac:
            col_radius[2 * i] -= e / radius  # explicit R factor
    if want_jac and cutoff > 0.0:
        # through h ~ R^-2: de_i/dR = sum_k de_i/dh_k (-2 h_k / R)
        s_dot = 0.0
        for k in range(n):
            s_dot += flux_weight[k] * taper_slope[k] / cutoff * (-2.0 * h[k] / radius)
        for i in range(n):
            dT = flux_weight[i] * taper_slope[i] / cutoff
            e = radius * flux_weight[i] * taper[i] / total
            col_radius[2 * i] -= radius * dT / total * (-2.0 * h[i] / radius) - e / total * s_dot
    f[nz] = speed
    f[nz + 1] = -radius
    f[nz + 2] = radius
    return True, dep_dradius, dep_dvolume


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
    b_r = B^-1 dfz/dR and b_v = B^-1 dfz/dV (not for a pinned line); returns whether the
    factorisation succeeded and the Sherman-Morrison denominator 1 - v^T bu."""
    if not factor(band, gh, lu_film, lu_solute):
        return False, 1.0
    nz = band.shape[1]
    for i in range(nz):
        b_r[i] = gh * rank_u[i]
    _solve_into(band, gh, lu_film, lu_solute, b_r, bu, w, m)
    if not pinned:
        _solve_into(band, gh, lu_film, lu_solute, col_radius, b_r, w, m)
        _solve_into(band, gh, lu_film, lu_solute, col_volume, b_v, w, m)
    denominator = 1.0
    for i in range(nz):
        denominator -= rank_v[i] * bu[i]
    return True, denominator


@njit(cache=True)
def thickest_face(z, cell_factor, radius):
    """The largest face height (R0) of the film, the centre's face height being the centre
    cell's (every cell is thinner than the cut-off once this is)."""
    n = cell_factor.shape[0]
    r2 = radius * radius
    h_last = z[0] * cell_factor[0] / r2
    largest = h_last
    for i in range(1, n):
        h = z[2 * i] * cell_factor[i] / r2
        face = 0.5 * (h + h_last)
        if face > largest:
            largest = face
        h_last = h
    return largest


@njit(cache=True)
def admissible(y, nz):
    """Positive cell volumes, contact radius and volume (indices nz, nz + 1)."""
    for i in range(0, nz, 2):
        if not y[i] > 0.0:
            return False
    return y[nz] > 0.0 and y[nz + 1] > 0.0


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
    rv_a, rv_b, rv_c, row_deposit, dep_dradius, dep_dvolume, pinned, out, w, m,
):  # fmt: skip
    """out = (I - gh J)^-1 r for the whole state [z, R, V, E, D] (`thinfilm.film_system`).

    The R and V rows do not read the cells (the film-measured angle's coupling is left
    out of the Jacobian), so their 2x2 block [[rv_a, rv_b], [rv_c, 1]] is solved first;
    the cells then take B^-1 of r_z + gh (dfz/dR dR + dfz/dV dV), with b_radius and
    b_volume = B^-1 dfz/dR, B^-1 dfz/dV, and Sherman-Morrison for the rank-one part
    -gh u v^T of the rescaled evaporation (bu = B^-1 gh u). E and D are passive integrals.
    """
    nz = band.shape[1]
    d_r = (r[nz] - rv_b * r[nz + 1]) / (rv_a - rv_b * rv_c)
    d_v = r[nz + 1] - rv_c * d_r
    _solve_into(band, gh, lu_film, lu_solute, r, out, w, m)
    if not pinned:
        for i in range(nz):
            out[i] += gh * (d_r * b_radius[i] + d_v * b_volume[i])
    dot = 0.0
    for i in range(nz):
        dot += rank_v[i] * out[i]
    scale = dot / sm_denominator
    deposit = 0.0
    for i in range(nz):
        out[i] += bu[i] * scale
        deposit += row_deposit[i] * out[i]
    out[nz] = d_r
    out[nz + 1] = d_v
    out[nz + 2] = r[nz + 2] + gh * d_r
    out[nz + 3] = r[nz + 3] + gh * (deposit + dep_dradius * d_r + dep_dvolume * d_v)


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


@njit(cache=True)
def lay_faces(substrate, positions, weights, amount, radius_old, radius_new):
    """Share `amount` among the sources at mapped positions `positions` (faces and cells)
    by `weights` and spread each share evenly over the radii xi R it swept in the step,
    on the equal bins of `substrate` over [0, 1]."""
    n_bins = substrate.shape[0]
    total = 0.0
    for j in range(weights.shape[0]):
        if weights[j] > 0.0:
            total += weights[j]
    for j in range(weights.shape[0]):
        if total > 0.0:
            if not weights[j] > 0.0:
                continue
            share = amount * weights[j] / total
            a = positions[j] * radius_old
            b = positions[j] * radius_new
        else:  # nothing flows anywhere: the step's deposit (if any) goes to the line
            if j > 0:
                break
            share = amount
            a = radius_old
            b = radius_new
        lo = min(a, b)
        hi = max(a, b)
        if hi - lo < 1e-12:
            substrate[min(n_bins - 1, int(lo * n_bins))] += share
            continue
        first = int(lo * n_bins)
        last = min(n_bins - 1, int(hi * n_bins))
        for k in range(first, last + 1):
            overlap = min((k + 1.0) / n_bins, hi) - max(k / n_bins, lo)
            if overlap > 0.0:
                substrate[k] += share * overlap / (hi - lo)


@njit(cache=True)
def error_norm(y, y_new, k1, k2, h, rtol, atol, nz, line_weight, dry):
    """Scaled error of a ROS2 step (embedded first-order solution y + h k1): RMS over
    the cells, and R and V (indices nz, nz + 1) each on their own times line_weight.

    The solute of a cell that is partly dry (dry fraction > 0) is left out: it is being
    laid down, fast (the step need not follow that decay, which the L-stable method
    damps), and what matters of it, the solute carried in and the deposit, is conserved
    exactly and controlled in the wet cells upstream."""
    total = 0.0
    for i in range(nz):
        if i % 2 == 1 and dry[i // 2] > 0.0:
            continue
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        e = 0.5 * h * (k1[i] + k2[i]) / scale
        total += e * e
    norm = math.sqrt(total / nz)
    for i in (nz, nz + 1):
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        e = abs(0.5 * h * (k1[i] + k2[i]) / scale) * line_weight
        if not e <= norm:  # also when e or norm is NaN
            norm = e if not math.isnan(norm) else norm
    return norm if math.isfinite(norm) else math.inf
