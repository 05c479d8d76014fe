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
def evaluate(
    z, radius, speed, dspeed_dradius, dspeed_dvolume,
    xi, xi_face, dxi, cell_factor, mobility, v0, flux_weight, cutoff, diffusion,
    want_jac, f, band, col_radius, col_volume, rank_u, rank_v, row_deposit, phi_out, deposit_out,
):  # fmt: skip
    """Fill f (length 2n+2: z part, then dR, dV, dE, dD) and, if want_jac, the Jacobian.

    Parameters are in the units of `thinfilm.film`: radius (R0), speed = dR/dt (R0/tau_ev)
    with its derivatives with respect to R and V, cell_factor_i = V0/(2 pi a_i) so that
    h_i = w_i cell_factor_i / R^2, mobility = gamma/(3 eta), diffusion = 1/Pe.

    Jacobian pieces: ``band[KU + i - j, j] = df_i/dz_j`` for the banded z block without
    the rank-one part of the evaporation rescaling, which is ``rank_u rank_v^T``;
    col_radius, col_volume are df_z/dR, df_z/dV; row_deposit is dD'/dz, and its R and V
    derivatives are returned as a pair. phi_out receives the face volume fluxes Phi_j,
    deposit_out the rate at which solute is left on the substrate at each face.

    Deposition: solute carried outwards through face j is left on the substrate there in
    the fraction 1 - T(h_j / cutoff), with h_j the face height and T the taper of the
    evaporation; through the last face (into the line cell) all of it. Where the film is
    thinner than the cut-off it no longer evaporates and hardly flows (mobility h^3): it
    stands for the drying edge of the drop, into which the solute of Eq. 11 is carried
    and where it stays. The fraction is smooth in h, so the right-hand side stays smooth.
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
    for k in range(n + 1):
        deposit_out[k] = 0.0
    dadv_dz = np.zeros(8)
    dphi_dh = np.zeros(4)  # derivatives with respect to h_{j-2}, h_{j-1}, h_j, h_{j+1}
    dpsi_dz = np.zeros(8)  # with respect to z[2j-4 .. 2j+3]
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
        up = j - 1 if phi > 0.0 else j
        c_up = conc[up]
        psi = phi * c_up
        # the fraction of the advected solute left on the substrate at this face
        left = 0.0
        dleft_dhf = 0.0
        if j == n - 1:
            left = 1.0
        elif cutoff > 0.0 and phi > 0.0:
            kept, kept_slope = _taper(hf / cutoff)
            left = 1.0 - kept
            dleft_dhf = -kept_slope / cutoff
        psi_adv = psi
        deposit = left * psi_adv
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
            f[2 * j + 1] += psi - deposit
        f[nz + 3] += deposit
        if not want_jac:
            continue
        # d phi / d h_k, k = j-2 .. j+1:  grad = K_j - K_{j-1}
        dgrad = np.zeros(4)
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
            b_w = 2 * (up - (j - 2))
            dpsi_dz[b_w] += -phi * c_up / z[2 * up]
            dpsi_dz[b_w + 1] += phi / z[2 * up]
        # the deposit's derivatives: left * d psi_adv + psi_adv * d left
        for b in range(8):
            dadv_dz[b] = left * dpsi_dz[b]
        ddep_dradius = left * dpsi_dradius
        ddep_dvolume = left * dpsi_dvolume
        if dleft_dhf != 0.0:
            for k in (j - 1, j):
                dadv_dz[2 * (k - (j - 2))] += psi_adv * dleft_dhf * 0.5 * cell_factor[k] / r2
                ddep_dradius += psi_adv * dleft_dhf * 0.5 * (-2.0 * h[k] / radius)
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
                band[KU + 2 * j + 1 - col, col] += dpsi_dz[b] - dadv_dz[b]
            row_deposit[col] += dadv_dz[b]
        col_radius[2 * (j - 1) + 1] -= dpsi_dradius
        col_volume[2 * (j - 1) + 1] -= dpsi_dvolume
        if j < n - 1:
            col_radius[2 * j + 1] += dpsi_dradius - ddep_dradius
            col_volume[2 * j + 1] += dpsi_dvolume - ddep_dvolume
        dep_dradius += ddep_dradius
        dep_dvolume += ddep_dvolume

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
    pentadiagonal film block (lu_film, rows KU2 + i - k, KU2 = 2) and a tridiagonal solute
    block (lu_solute, rows 1 + i - k), each factored without pivoting. The solute block
    is an upwind transport operator (an M-matrix); the film block is I plus a fourth-order
    diffusion, whose pivots stay near its diagonal; a pivot below 1e-10 of its row is
    reported so that the caller can shorten the step.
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
        for k in range(max(0, i - 1), min(n - 1, i + 2)):
            value = -gh * band[KU + 2 * i - 2 * k, 2 * k + 1]
            if i == k:
                value += 1.0
            lu_solute[1 + i - k, k] = value
    if not _lu_inplace(lu_film, n, 2, 2):
        return False
    return _lu_inplace(lu_solute, n - 1, 1, 1)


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
    nz = band.shape[1]
    n = (nz + 1) // 2
    w = np.empty(n)
    for i in range(n):
        w[i] = rhs[2 * i]
    _lu_solve(lu_film, n, 2, 2, w)
    m = np.empty(n - 1)
    for i in range(n - 1):
        value = rhs[2 * i + 1]
        # + gh J_mw w: solute rows depend on the film cells within KL/KU of the band
        row = 2 * i + 1
        for col in range(max(0, row - KL), min(nz, row + KU + 1)):
            if col % 2 == 0:
                value += gh * band[KU + row - col, col] * w[col // 2]
        m[i] = value
    _lu_solve(lu_solute, n - 1, 1, 1, m)
    for i in range(n):
        out[2 * i] = w[i]
    for i in range(n - 1):
        out[2 * i + 1] = m[i]


@njit(cache=True)
def lay_faces(substrate, xi_face, weights, amount, radius_old, radius_new):
    """Share `amount` among the faces by `weights` and spread each share evenly over the
    radii xi_j R swept in the step, on the equal bins of `substrate` over [0, 1]."""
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
            a = xi_face[j] * radius_old
            b = xi_face[j] * radius_new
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
def error_norm(y, y_new, k1, k2, h, rtol, atol, nz, line_weight):
    """Scaled error of a ROS2 step (embedded first-order solution y + h k1): RMS over
    the cells, and R and V (indices nz, nz + 1) each on their own times line_weight."""
    total = 0.0
    for i in range(nz):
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
