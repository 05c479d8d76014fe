"""The compiled right-hand side of the film and its Jacobian, assembled face by face.

Both are written from the face fluxes: the volume flux Phi_j and the solute flux Psi_j of
face j enter the two cells it separates with opposite signs, and so do their derivatives.
The column sums of the Jacobian over the cells therefore vanish to round-off, which is what
keeps the linearly implicit integrator conservative (`thinfilm.integrator`).

`evaluate` is the entry point; every other function here is one of its steps, inlined
into it by numba (``inline="always"``), so that the pieces cost nothing over one long
loop. They live in this one module because numba's cache checks only the file of the
function it compiled: a step edited in another file would leave a stale `evaluate`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._layout import KU


# ---------------------------------------------------------------------------- small functions
@njit(cache=True, inline="always")
def _taper(x):
    """C^2 smooth step and its derivative on [0, 1]."""
    if x <= 0.0:
        return 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0
    value = x * x * x * (10.0 + x * (6.0 * x - 15.0))
    slope = 30.0 * x * x * (1.0 - x) * (1.0 - x)
    return value, slope


@njit(cache=True, inline="always")
def _taper_integral(x):
    """The antiderivative G of `_taper` with G(0) = 0 (x - 1/2 beyond 1)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return x - 0.5
    return x * x * x * x * (2.5 + x * (x - 3.0))


@njit(cache=True, inline="always")
def _taper_curvature(x):
    """The second derivative of `_taper` (0 outside [0, 1])."""
    if x <= 0.0 or x >= 1.0:
        return 0.0
    return 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)


@njit(cache=True, inline="always")
def _mean_taper(a, b):
    """Mean of `_taper` over a cell whose scaled height runs linearly from a to b, and its
    derivatives in a and b: (G(b) - G(a)) / (b - a), by its midpoint expansion
    T(m) + T''(m) d^2 / 24 where the span d = b - a is too small for the difference."""
    if a >= 1.0 and b >= 1.0:
        return 1.0, 0.0, 0.0
    if a <= 0.0 and b <= 0.0:
        return 0.0, 0.0, 0.0
    span = b - a
    if abs(span) < 1e-4:
        mid = 0.5 * (a + b)
        value, slope = _taper(mid)
        value += _taper_curvature(mid) * span * span / 24.0
        curv = _taper_curvature(mid)
        # derivatives of T(m) + T''(m) d^2/24 to first order in d
        return value, 0.5 * slope - curv * span / 12.0, 0.5 * slope + curv * span / 12.0
    mean = (_taper_integral(b) - _taper_integral(a)) / span
    value_a, _ = _taper(a)
    value_b, _ = _taper(b)
    return mean, (mean - value_a) / span, (value_b - mean) / span


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _dry_edge(h, xi_face, dxi, cutoff, dry, i):
    """Where the film of the partly dry cell i, linear between its face heights, crosses
    the cut-off (xi)."""
    inner = h[0] if i == 0 else 0.5 * (h[i - 1] + h[i])
    if inner >= cutoff:  # the outer part is dry
        return xi_face[i] + (1.0 - dry[i]) * dxi
    return xi_face[i + 1] - (1.0 - dry[i]) * dxi


@njit(cache=True, inline="always")
def _van_leer(a, b):
    """van Leer's limited slope 2ab/(a+b) of two one-sided differences (0 unless they have
    the same sign), and its derivatives in a and b."""
    if not a * b > 0.0:
        return 0.0, 0.0, 0.0
    total = a + b
    return 2.0 * a * b / total, 2.0 * b * b / (total * total), 2.0 * a * a / (total * total)


# ---------------------------------------------------------------------------- cell quantities
@njit(cache=True, inline="always")
def _heights_and_concentrations(z, cell_factor, radius):
    """Cell heights h_i = w_i cell_factor_i / R^2 and concentrations m_i / w_i (the line
    cell's 0: it holds no solute)."""
    n = cell_factor.shape[0]
    r2 = radius * radius
    h = np.empty(n)
    for i in range(n):
        h[i] = z[2 * i] * cell_factor[i] / r2
    conc = np.zeros(n)
    for i in range(n - 1):
        conc[i] = z[2 * i + 1] / z[2 * i]
    return h, conc


@njit(cache=True, inline="always")
def _limited_slopes(conc):
    """van Leer's limited slope of the concentration in each solute cell, and its
    derivatives in the differences to the inner (a) and outer (b) neighbour.

    Zero in the centre cell (its mirror image is itself) and in the last solute cell (the
    line cell holds no solute)."""
    n = conc.shape[0]
    slope = np.zeros(n)
    slope_a = np.zeros(n)
    slope_b = np.zeros(n)
    for i in range(1, n - 2):
        slope[i], slope_a[i], slope_b[i] = _van_leer(conc[i] - conc[i - 1], conc[i + 1] - conc[i])
    return slope, slope_a, slope_b


@njit(cache=True, inline="always")
def _dry_fractions(h, cutoff, dry):
    """Fill `dry` with each cell's dry fraction between its face heights (the centre's
    face height is the centre cell's, the line's 0); return its derivatives in h_{i-1},
    h_i, h_{i+1} as an (n, 3) array."""
    n = h.shape[0]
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
    return dry_dh


@njit(cache=True, inline="always")
def _curvature(h, xi, xi_face, dxi):
    """K_i = R^2 kappa_i, and the tridiagonal operator on h it is (h = 0 at the line: a
    ghost cell -h beyond it): K, lower, diag, upper."""
    n = h.shape[0]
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
    return kap, lower, diag, upper


# ---------------------------------------------------------------------------- one face
# These take and return numbers only: an array handed to an inlined function is a new
# reference, counted up and down at every call, which in the loop over the faces cost
# 15-30 % of a right-hand side and 50-80 % of a Jacobian (measured at n_cells = 64, 200).
@njit(cache=True, inline="always")
def _volume_flux(j, h_inner, h_outer, kap_inner, kap_outer, xf, speed, prefactor, flux_scale):
    """The volume flux Phi_j through face j at xi = xf, between cells of heights h_inner
    and h_outer and curvatures kap_inner and kap_outer; and its parts: face height,
    curvature difference, capillary flux q, donor cell, grid-motion height and its slope.

    Phi = 2 pi R xi / V0 (q - xi R' h) (`thinfilm.film`): the second term is the flux of
    the mapped coordinate's motion. It carries the face height, but never more than twice
    the donor cell's (the cell it leaves, inner for a receding line): a cell emptied by a
    fast line over a thin film then stops draining instead of going negative (measured:
    theta_R = 0.08, k_ev = 1e-3 failed at V = 0.17 without it); on a smooth film the
    donor is never below half the face height, so nothing changes."""
    hf = 0.5 * (h_inner + h_outer)
    grad = kap_outer - kap_inner
    q = flux_scale * hf * hf * hf * grad
    donor = j - 1 if speed < 0.0 else j
    h_donor = h_inner if speed < 0.0 else h_outer
    h_grid = hf
    dgrid_donor = 0.0
    if 2.0 * h_donor < hf:
        h_grid = 2.0 * h_donor
        dgrid_donor = 2.0
    phi = prefactor * xf * (q - xf * speed * h_grid)
    return phi, hf, grad, q, donor, h_grid, dgrid_donor


@njit(cache=True, inline="always")
def _upwind(j, phi):
    """The upwind cell of face j and the side of it the face is on (+-1/2): the solute
    flux carries that cell's concentration reconstructed at the face."""
    if phi > 0.0:
        return j - 1, 0.5
    return j, -0.5


@njit(cache=True, inline="always")
def _receiver(j, phi):
    """The cell face j's flux flows into, and the flow's direction (+-1)."""
    if phi > 0.0:
        return j, 1.0
    return j - 1, -1.0


@njit(cache=True, inline="always")
def _left_fraction(j, n, phi, dry_receiver):
    """The fraction of face j's advected solute left on the substrate at the face: all of
    it if it flows into the line cell or into a cell dry throughout, none into a wet or a
    partly dry cell (whose content counts as deposited in the share of its dry fraction,
    `thinfilm.kernels.deposited_share`)."""
    if j == n - 1 and phi > 0.0:
        return 1.0
    if dry_receiver == 1.0:
        return 1.0
    return 0.0


@njit(cache=True, inline="always")
def _diffusion_coefficient(diffusion, xf, v0, dxi):
    """The factor of hf (c_j - c_{j-1}) in the diffusive solute flux of the face at xf."""
    return 2.0 * math.pi * diffusion * xf / (v0 * dxi)


# ---------------------------------------------------------------------------- fluxes of every face
@njit(cache=True, inline="always")
def _face_fluxes(
    h, conc, slope, kap, dry, xi_face, speed, prefactor, flux_scale, cutoff, diffusion, v0, dxi,
    f, phi_out, deposit_out, deposit_at,
):  # fmt: skip
    """Add the volume and solute fluxes of every interior face to the cells it separates,
    and the solute it leaves on the substrate to D'; Phi_j into phi_out, the deposits into
    deposit_out."""
    n = h.shape[0]
    nz = 2 * n - 1
    for j in range(1, n):
        xf = xi_face[j]
        phi, hf, _, _, _, _, _ = _volume_flux(j, h[j - 1], h[j], kap[j - 1], kap[j], xf, speed, prefactor, flux_scale)
        phi_out[j] = phi
        up, side = _upwind(j, phi)
        # a cell dry throughout holds solute on the substrate: it does not flow
        psi_adv = phi * (conc[up] + side * slope[up]) if dry[up] != 1.0 else 0.0
        receiver, direction = _receiver(j, phi)
        deposit = direction * _left_fraction(j, n, phi, dry[receiver]) * psi_adv
        deposit_out[j] = deposit
        deposit_at[j] = xf
        if deposit != 0.0 and up < n - 1 and 0.0 < dry[up] < 1.0:
            # out of a partly dry cell: the solute leaves its wet part where the film
            # crosses the cut-off, inside that cell
            deposit_at[j] = _dry_edge(h, xi_face, dxi, cutoff, dry, up)
        elif deposit != 0.0 and receiver == n - 1 and 0.0 < dry[n - 1] < 1.0:
            # into the line cell from a wet one: it flows on to where the line cell's film
            # crosses the cut-off
            deposit_at[j] = _dry_edge(h, xi_face, dxi, cutoff, dry, n - 1)
        psi = psi_adv
        if diffusion > 0.0 and j < n - 1:
            psi -= _diffusion_coefficient(diffusion, xf, v0, dxi) * hf * (conc[j] - conc[j - 1])
        f[2 * j] += phi
        f[2 * (j - 1)] -= phi
        f[2 * (j - 1) + 1] -= psi
        if j < n - 1:
            f[2 * j + 1] += psi
        if receiver < n - 1:
            f[2 * receiver + 1] -= deposit
        f[nz + 3] += deposit


# ---------------------------------------------------------------------------- Jacobian of the fluxes
# One pass over the faces per block. The volume flux fills the film's rows (even), the
# solute fluxes and deposits the solute's (odd) and D's: every entry takes its terms in
# the order of the faces, as a single pass would add them.
@njit(cache=True, inline="always")
def _volume_flux_jacobian(
    h, kap, lower, diag, upper, xi_face, radius, r2, cell_factor,
    speed, dspeed_dradius, dspeed_dvolume, prefactor, flux_scale, band, col_radius, col_volume,
):  # fmt: skip
    """The derivatives of every face's Phi_j in h_{j-2} .. h_{j+1}, R and V, added to the
    film's rows; returned as dphi_dh (n+1, 4), dphi_dradius and dphi_dvolume (n+1)."""
    n = h.shape[0]
    dphi_dh = np.zeros((n + 1, 4))
    dphi_dradius = np.zeros(n + 1)
    dphi_dvolume = np.zeros(n + 1)
    dgrad = np.zeros(4)
    for j in range(1, n):
        xf = xi_face[j]
        phi, hf, grad, q, donor, h_grid, dgrid_donor = _volume_flux(
            j, h[j - 1], h[j], kap[j - 1], kap[j], xf, speed, prefactor, flux_scale
        )
        # grad = K_j - K_{j-1}: K_j depends on h_{j-1}, h_j, h_{j+1}; K_{j-1} on h_{j-2}, h_{j-1}, h_j
        dgrad[:] = 0.0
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
                dphi_dh[j, a] = prefactor * xf * (dq - dh_grid * xf * speed)
            else:
                dphi_dh[j, a] = prefactor * xf * dq
        dphi_dspeed = -prefactor * xf * xf * h_grid
        # R at fixed h and speed: prefactor ~ R, flux_scale ~ R^-3
        d_radius = (phi - 3.0 * prefactor * xf * q) / radius
        for a in range(4):
            k = j - 2 + a
            if 0 <= k < n:
                d_radius += dphi_dh[j, a] * (-2.0 * h[k] / radius)
        d_radius += dphi_dspeed * dspeed_dradius
        dphi_dradius[j] = d_radius
        dphi_dvolume[j] = dphi_dspeed * dspeed_dvolume
        for a in range(4):
            k = j - 2 + a
            if not 0 <= k < n:
                continue
            col = 2 * k
            value = dphi_dh[j, a] * cell_factor[k] / r2
            band[KU + 2 * j - col, col] += value
            band[KU + 2 * (j - 1) - col, col] -= value
        col_radius[2 * j] += dphi_dradius[j]
        col_radius[2 * (j - 1)] -= dphi_dradius[j]
        col_volume[2 * j] += dphi_dvolume[j]
        col_volume[2 * (j - 1)] -= dphi_dvolume[j]
    return dphi_dh, dphi_dradius, dphi_dvolume


@njit(cache=True, inline="always")
def _solute_flux_jacobian(
    z, h, conc, slope, slope_a, slope_b, dry, dry_dh, phi_face, xi_face, radius, r2, cell_factor,
    cutoff, diffusion, v0, dxi, dphi_dh, dphi_dradius, dphi_dvolume,
):  # fmt: skip
    """The derivatives of every face's solute flux Psi_j (advected Phi_j c_face, and
    diffusive -diff_coef hf (c_j - c_{j-1})) and of its deposit direction left Psi_adv in
    z[2j-4 .. 2j+3], R and V: dpsi_dz and dadv_dz (n+1, 8), dpsi_dradius, dpsi_dvolume,
    ddep_dradius, ddep_dvolume, and the fraction left at each face (n+1)."""
    n = h.shape[0]
    dpsi_dz = np.zeros((n + 1, 8))
    dadv_dz = np.zeros((n + 1, 8))
    dpsi_dradius = np.zeros(n + 1)
    dpsi_dvolume = np.zeros(n + 1)
    ddep_dradius = np.zeros(n + 1)
    ddep_dvolume = np.zeros(n + 1)
    leaves = np.zeros(n + 1)
    for j in range(1, n):
        phi = phi_face[j]
        up, side = _upwind(j, phi)
        c_up = conc[up] + side * slope[up] if dry[up] != 1.0 else 0.0
        # advected: Psi_adv = Phi_j c_face
        for a in range(4):
            k = j - 2 + a
            if 0 <= k < n:
                dpsi_dz[j, 2 * a] = c_up * dphi_dh[j, a] * cell_factor[k] / r2
        d_radius = c_up * dphi_dradius[j]
        d_volume = c_up * dphi_dvolume[j]
        if up < n - 1 and dry[up] != 1.0:
            # d c_face / d c_k for k = up - 1, up, up + 1 (the slope's stencil)
            for k, dface in (
                (up - 1, -side * slope_a[up]),
                (up, 1.0 + side * (slope_a[up] - slope_b[up])),
                (up + 1, side * slope_b[up]),
            ):
                if dface == 0.0 or k < 0 or k >= n - 1 or dry[k] == 1.0:
                    continue
                b_w = 2 * (k - (j - 2))
                dpsi_dz[j, b_w] += -phi * dface * conc[k] / z[2 * k]
                dpsi_dz[j, b_w + 1] += phi * dface / z[2 * k]
        # the deposit, direction left d Psi_adv: left is 0 or 1 (`_left_fraction`), with
        # no derivative of its own
        receiver, direction = _receiver(j, phi)
        left = _left_fraction(j, n, phi, dry[receiver])
        leaves[j] = left
        if left != 0.0:
            for b in range(8):
                dadv_dz[j, b] = direction * left * dpsi_dz[j, b]
            ddep_dradius[j] = direction * left * d_radius
            ddep_dvolume[j] = direction * left * d_volume
        # diffusive (none through the line cell's faces)
        if diffusion > 0.0 and j < n - 1:
            diff_coef = _diffusion_coefficient(diffusion, xi_face[j], v0, dxi)
            hf = 0.5 * (h[j - 1] + h[j])
            dc = conc[j] - conc[j - 1]
            for k, sign in ((j - 1, -1.0), (j, 1.0)):
                b_w = 2 * (k - (j - 2))
                dh = -diff_coef * 0.5 * dc
                dpsi_dz[j, b_w] += dh * cell_factor[k] / r2
                d_radius += dh * (-2.0 * h[k] / radius)
                if dry[k] != 1.0:
                    dcoef = -diff_coef * hf * sign
                    dpsi_dz[j, b_w] += dcoef * (-conc[k] / z[2 * k])
                    dpsi_dz[j, b_w + 1] += dcoef / z[2 * k]
        dpsi_dradius[j] = d_radius
        dpsi_dvolume[j] = d_volume
    return dpsi_dz, dpsi_dradius, dpsi_dvolume, dadv_dz, ddep_dradius, ddep_dvolume, leaves


@njit(cache=True, inline="always")
def _scatter_solute_jacobian(
    phi_face, leaves, dpsi_dz, dpsi_dradius, dpsi_dvolume, dadv_dz, ddep_dradius, ddep_dvolume,
    band, col_radius, col_volume, row_deposit,
):  # fmt: skip
    """Add every face's solute-flux derivatives to the rows of the cells it separates (+
    and -), and those of its deposit (if it leaves solute) to the receiving cell's solute
    row and to D's row; return dD'/dR and dD'/dV of the faces' deposits."""
    n = phi_face.shape[0] - 1
    nz = 2 * n - 1
    dep_dradius = 0.0
    dep_dvolume = 0.0
    for j in range(1, n):
        receiver, _ = _receiver(j, phi_face[j])
        deposits = leaves[j] != 0.0
        for b in range(8):
            col = 2 * j - 4 + b
            if col < 0 or col >= nz or (dpsi_dz[j, b] == 0.0 and dadv_dz[j, b] == 0.0):
                continue
            band[KU + 2 * (j - 1) + 1 - col, col] -= dpsi_dz[j, b]
            if j < n - 1:
                band[KU + 2 * j + 1 - col, col] += dpsi_dz[j, b]
            if deposits:
                if receiver < n - 1:
                    band[KU + 2 * receiver + 1 - col, col] -= dadv_dz[j, b]
                row_deposit[col] += dadv_dz[j, b]
        col_radius[2 * (j - 1) + 1] -= dpsi_dradius[j]
        col_volume[2 * (j - 1) + 1] -= dpsi_dvolume[j]
        if j < n - 1:
            col_radius[2 * j + 1] += dpsi_dradius[j]
            col_volume[2 * j + 1] += dpsi_dvolume[j]
        if deposits:
            if receiver < n - 1:
                col_radius[2 * receiver + 1] -= ddep_dradius[j]
                col_volume[2 * receiver + 1] -= ddep_dvolume[j]
            dep_dradius += ddep_dradius[j]
            dep_dvolume += ddep_dvolume[j]
    return dep_dradius, dep_dvolume


# ---------------------------------------------------------------------------- cell sources
@njit(cache=True, inline="always")
def _dry_cell_deposit(
    z, radius, nz, dry, dry_rate, want_jac, f, deposit_out, band, col_radius, row_deposit, dep_dradius,
):  # fmt: skip
    """Lay down the solute a cell dry throughout still holds, at the rate dry_rate; return
    dD'/dR with its R derivative added to `dep_dradius`.

    That solute already counts as deposited (`deposited_share`: the share f_i = 1 of its
    content), so this moves it from the cell to D without changing the deposited total."""
    n = dry.shape[0]
    for i in range(n - 1):
        if dry[i] != 1.0:
            continue
        row = 2 * i + 1
        sink = dry_rate * z[row]
        f[row] -= sink
        f[nz + 3] += sink
        deposit_out[n + 1 + i] = sink
        if not want_jac:
            continue
        band[KU, row] -= dry_rate
        row_deposit[row] += dry_rate
        col_radius[row] += sink / radius  # dry_rate ~ 1/R
        dep_dradius -= sink / radius
    return dep_dradius


@njit(cache=True, inline="always")
def _evaporation(h, radius, cell_factor, r2, flux_weight, cutoff, want_jac, f, band, col_radius, rank_u, rank_v):
    """Subtract the evaporation e_i = R T_i / S from the cells, T_i = weight_i <taper(h /
    cutoff)>_i, S = sum T_i, so that sum e_i = R exactly; with want_jac its banded part,
    the rank-one part -u v^T of the rescaling and its R column. False if S = 0 (the whole
    film thinner than the cut-off).

    <taper>_i is the taper's mean over the cell with its height linear about the cell mean
    h_i, its slope the difference of the face heights (those of `_dry_fractions`: the
    centre cell's own at the axis, 0 at the line), limited so that the profile stays >= 0:
    not the taper of the cell mean. A band thinner than a cell then evaporates in
    proportion to the part of the cell it covers, so that the evaporation, and with it the
    deposit, converges smoothly in the grid instead of jumping as the band crosses a cell;
    a cell that empties stops evaporating (its profile keeps its mean).
    """
    n = h.shape[0]
    total = 0.0
    taper = np.ones(n)
    # dT_i/dh_{i-1}, dT_i/dh_i, dT_i/dh_{i+1} (without the weight)
    taper_dh = np.zeros((n, 3))
    if cutoff > 0.0:
        for i in range(n):
            # the slope between the face heights, s = outer - inner, and ds/dh_{i-1,i,i+1}
            inner = h[0] if i == 0 else 0.5 * (h[i - 1] + h[i])
            outer = 0.0 if i == n - 1 else 0.5 * (h[i] + h[i + 1])
            span = outer - inner
            ds0 = 0.0 if i == 0 else -0.5
            ds1 = (-1.0 if i == 0 else -0.5) + (0.0 if i == n - 1 else 0.5)
            ds2 = 0.0 if i == n - 1 else 0.5
            if abs(span) > 2.0 * h[i]:  # limited: the profile stays >= 0
                sign = 1.0 if span > 0.0 else -1.0
                span = 2.0 * sign * h[i]
                ds0, ds1, ds2 = 0.0, 2.0 * sign, 0.0
            taper[i], d_a, d_b = _mean_taper((h[i] - 0.5 * span) / cutoff, (h[i] + 0.5 * span) / cutoff)
            # a = h_i - s/2, b = h_i + s/2
            taper_dh[i, 0] = (-0.5 * d_a + 0.5 * d_b) * ds0 / cutoff
            taper_dh[i, 1] = (d_a + d_b + (-0.5 * d_a + 0.5 * d_b) * ds1) / cutoff
            taper_dh[i, 2] = (-0.5 * d_a + 0.5 * d_b) * ds2 / cutoff
    for i in range(n):
        total += flux_weight[i] * taper[i]
    if not total > 0.0:
        return False
    for i in range(n):
        e = radius * flux_weight[i] * taper[i] / total
        f[2 * i] -= e
        if want_jac:
            col_radius[2 * i] -= e / radius  # explicit R factor
            rank_u[2 * i] = e / total
    if want_jac and cutoff > 0.0:
        # de_i/dh_k = R w_i dT_i/dh_k / S - (e_i/S) dS/dh_k, dS/dh_k = sum_i w_i dT_i/dh_k
        ds_dh = np.zeros(n)
        for i in range(n):
            for a in range(3):
                k = i - 1 + a
                if 0 <= k < n and taper_dh[i, a] != 0.0:
                    ds_dh[k] += flux_weight[i] * taper_dh[i, a]
                    band[KU + 2 * i - 2 * k, 2 * k] -= (
                        radius * flux_weight[i] * taper_dh[i, a] / total * cell_factor[k] / r2
                    )
        for k in range(n):
            rank_v[2 * k] = ds_dh[k] * cell_factor[k] / r2
        # through h ~ R^-2: de_i/dR = sum_k de_i/dh_k (-2 h_k / R)
        s_dot = 0.0
        for k in range(n):
            s_dot += ds_dh[k] * (-2.0 * h[k] / radius)
        for i in range(n):
            e = radius * flux_weight[i] * taper[i] / total
            own = 0.0
            for a in range(3):
                k = i - 1 + a
                if 0 <= k < n:
                    own += taper_dh[i, a] * (-2.0 * h[k] / radius)
            col_radius[2 * i] -= radius * flux_weight[i] * own / total - e / total * s_dot
    return True


# ---------------------------------------------------------------------------- the entry point
@njit(cache=True)
def evaluate(
    z, radius, speed, dspeed_dradius, dspeed_dvolume,
    xi, xi_face, dxi, cell_factor, mobility, v0, flux_weight, cutoff, diffusion, dry_rate,
    want_jac, f, band, col_radius, col_volume, rank_u, rank_v, row_deposit, phi_out, deposit_out, deposit_at, dry,
):  # fmt: skip
    """Fill f (length 2n+2: z part, then dR, dV, dE, dD) and, if want_jac, the Jacobian.

    Parameters are in the units of `thinfilm.film`: radius (R0), speed = dR/dt (R0/tau_ev)
    with its derivatives with respect to R and V, cell_factor_i = V0/(2 pi a_i) so that
    h_i = w_i cell_factor_i / R^2, mobility = gamma/(3 eta), diffusion = 1/Pe.

    Jacobian pieces: ``band[KU + i - j, j] = df_i/dz_j`` for the banded z block without
    the rank-one part of the evaporation rescaling, which is ``rank_u rank_v^T``;
    col_radius, col_volume are df_z/dR, df_z/dV; row_deposit is dD'/dz, and its R and V
    derivatives are returned after the success flag (False: the whole film is thinner
    than the cut-off). phi_out receives the face volume fluxes Phi_j.

    Deposition: solute is left on the substrate where the film is thinner than the
    cut-off, the drying edge of the drop (there it no longer evaporates and hardly flows,
    mobility h^3). Each cell's dry fraction f_i (returned in `dry`) is the part of it
    where the film, linear between the face heights, is thinner than the cut-off. A cell's
    solute is its content spread evenly over the cell, and the share f_i of it is on the
    substrate already (`thinfilm.kernels.deposited_share`; the deposited fraction of a state is D + sum f_i
    m_i): as the dry edge sweeps across a cell the deposit grows with the part it has
    overtaken. Solute a face carries into the line cell or into a cell dry throughout is
    left at the face, or, if it leaves a partly dry cell, where that cell's film crosses
    the cut-off (`deposit_at`); a cell dry throughout lays down what it still holds at
    dry_rate (`thinfilm.film.DRY_DEPOSIT_RATE` J/cutoff), over its annulus: both move
    solute that counts as deposited already from the cells to D. Rates at the faces, then
    the cells, go to deposit_out. As the grid is refined this converges, at second order,
    to one sharp rule whatever the number of cells across the tapered band: solute is
    deposited where it enters, or is overtaken by, film thinner than the cut-off. The
    rule before, each cell's whole solute drained at dry_rate * f_i and a share f_i of a
    face's inflow left at the face, laid a cell's solute in a lump as the edge entered
    it, so that the deposited fraction had no order in the grid; a smooth fraction
    1 - T(h/cutoff) of the flux at every face would not converge either: the finer the
    grid, the more faces take a share.
    """
    n = xi.shape[0]
    nz = 2 * n - 1
    r2 = radius * radius
    h, conc = _heights_and_concentrations(z, cell_factor, radius)
    dry_dh = _dry_fractions(h, cutoff, dry)
    for i in range(n):
        if dry[i] == 1.0:
            conc[i] = 0.0  # the solute of a cell dry throughout is on the substrate: it does not flow
    slope, slope_a, slope_b = _limited_slopes(conc)
    kap, lower, diag, upper = _curvature(h, xi, xi_face, dxi)

    f[:] = 0.0
    phi_out[0] = 0.0
    phi_out[n] = 0.0
    deposit_out[:] = 0.0
    prefactor = 2.0 * math.pi * radius / v0
    flux_scale = mobility / (r2 * radius * dxi)
    _face_fluxes(
        h, conc, slope, kap, dry, xi_face, speed, prefactor, flux_scale, cutoff, diffusion, v0, dxi,
        f, phi_out, deposit_out, deposit_at,
    )  # fmt: skip

    dep_dradius = 0.0
    dep_dvolume = 0.0
    if want_jac:
        band[:, :] = 0.0
        col_radius[:] = 0.0
        col_volume[:] = 0.0
        rank_u[:] = 0.0
        rank_v[:] = 0.0
        row_deposit[:] = 0.0
        dphi_dh, dphi_dradius, dphi_dvolume = _volume_flux_jacobian(
            h, kap, lower, diag, upper, xi_face, radius, r2, cell_factor,
            speed, dspeed_dradius, dspeed_dvolume, prefactor, flux_scale, band, col_radius, col_volume,
        )  # fmt: skip
        dpsi_dz, dpsi_dradius, dpsi_dvolume, dadv_dz, ddep_dradius, ddep_dvolume, leaves = _solute_flux_jacobian(
            z,
            h,
            conc,
            slope,
            slope_a,
            slope_b,
            dry,
            dry_dh,
            phi_out,
            xi_face,
            radius,
            r2,
            cell_factor,
            cutoff,
            diffusion,
            v0,
            dxi,
            dphi_dh,
            dphi_dradius,
            dphi_dvolume,
        )
        dep_dradius, dep_dvolume = _scatter_solute_jacobian(
            phi_out, leaves, dpsi_dz, dpsi_dradius, dpsi_dvolume, dadv_dz, ddep_dradius, ddep_dvolume,
            band, col_radius, col_volume, row_deposit,
        )  # fmt: skip

    if cutoff > 0.0:
        dep_dradius = _dry_cell_deposit(
            z, radius, nz, dry, dry_rate, want_jac, f, deposit_out, band, col_radius, row_deposit, dep_dradius
        )
    if not _evaporation(h, radius, cell_factor, r2, flux_weight, cutoff, want_jac, f, band, col_radius, rank_u, rank_v):
        return False, 0.0, 0.0
    f[nz] = speed
    f[nz + 1] = -radius
    f[nz + 2] = radius
    return True, dep_dradius, dep_dvolume
