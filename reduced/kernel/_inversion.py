"""Inversion of a run's sample table: the volume at which the line passes a radius, and the deposit.

Between stored samples ln R is the quintic Hermite interpolant (`hermite5`) of the samples'
values and first two derivatives (columns COL_RHO, COL_DRHO, COL_D2RHO over COL_SIGMA), the
same interpolant the event location uses for its first guess.

A deposit profile asks for a thousand radii at once. `fractions` answers them in passes:
the logarithms of all radii (numpy's, vectorised); the sample interval of each (walking the
sorted radii, so the interval of one query starts the next search) and, once per interval,
the interpolant's polynomial coefficients and those of an inverse interpolant that guesses
the root to ~1e-7; then per radius two Newton steps from that guess, checked against the
stopping rule of the plain bracketed iteration (`fraction_inside_reference`), which takes
over wherever the check fails. Splitting the passes keeps the long chain of dependent
floating-point operations of one radius free of hard-to-predict branches, so that the
processor overlaps the radii. Both paths converge to the same root to round-off: F agrees
to 5e-15 on the tested scenes (the tests allow 1e-13). `annulus_means` runs the same passes
over a profile's bin edges and turns F into the annulus means in the same compiled call.
"""

from __future__ import annotations

import math

import numpy as np

from ._layout import COL_D2RHO, COL_DRHO, COL_RHO, COL_SIGMA, kernel_jit, kernel_jit_inline


@kernel_jit
def hermite5(u, h, y0, d0, s0, y1, d1, s1):
    """Quintic Hermite interpolant on [0, 1] and its derivative in u."""
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    u5 = u4 * u
    h00 = 1 - 10 * u3 + 15 * u4 - 6 * u5
    h10 = u - 6 * u3 + 8 * u4 - 3 * u5
    h20 = 0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5
    h01 = 10 * u3 - 15 * u4 + 6 * u5
    h11 = -4 * u3 + 7 * u4 - 3 * u5
    h21 = 0.5 * u3 - u4 + 0.5 * u5
    g00 = -30 * u2 + 60 * u3 - 30 * u4
    g10 = 1 - 18 * u2 + 32 * u3 - 15 * u4
    g20 = u - 4.5 * u2 + 6 * u3 - 2.5 * u4
    g01 = 30 * u2 - 60 * u3 + 30 * u4
    g11 = -12 * u2 + 28 * u3 - 15 * u4
    g21 = 1.5 * u2 - 4 * u3 + 2.5 * u4
    hh = h * h
    value = h00 * y0 + h10 * h * d0 + h20 * hh * s0 + h01 * y1 + h11 * h * d1 + h21 * hh * s1
    slope = g00 * y0 + g10 * h * d0 + g20 * hh * s0 + g01 * y1 + g11 * h * d1 + g21 * hh * s1
    return value, slope


@kernel_jit
def _sigma_at(table, target, hint):
    """Smallest sigma = -ln V at which ln R <= target (ln R is non-increasing in sigma).

    Returns sigma and the index of the first sample at or below the target (the `hint` of
    the next query, at a larger radius). Between samples, bracketed Newton iterations invert the
    Hermite interpolant.
    """
    n = table.shape[0]
    if target >= table[0, COL_RHO]:
        return 0.0, n - 1
    if target < table[n - 1, COL_RHO]:
        return np.inf, n - 1
    # first index hi with rho[hi] <= target; `hint` (the answer for a smaller radius) is an
    # upper bound when queries come in increasing order, and a few steps back find it
    hi = hint if 0 < hint < n and table[hint, COL_RHO] <= target else n - 1
    steps = 0
    while hi > 1 and table[hi - 1, COL_RHO] <= target and steps < 8:
        hi -= 1
        steps += 1
    if hi > 1 and table[hi - 1, COL_RHO] <= target:
        lo = 0
        while hi - lo > 1:  # bisection for the rest
            mid = (lo + hi) // 2
            if table[mid, COL_RHO] <= target:
                hi = mid
            else:
                lo = mid
    a = hi - 1
    s0 = table[a, COL_SIGMA]
    y0 = table[a, COL_RHO]
    y1 = table[hi, COL_RHO]
    h = table[hi, COL_SIGMA] - s0
    if h <= 0.0 or y0 == y1:
        return (table[hi, COL_SIGMA] if y1 <= target else s0), hi
    d0 = table[a, COL_DRHO]
    dd0 = table[a, COL_D2RHO]
    d1 = table[hi, COL_DRHO]
    dd1 = table[hi, COL_D2RHO]
    u_lo = 0.0
    u_hi = 1.0
    u = (y0 - target) / (y0 - y1)
    for _ in range(60):
        value, slope = hermite5(u, h, y0, d0, dd0, y1, d1, dd1)
        res = value - target
        if res > 0.0:
            u_lo = u
        else:
            u_hi = u
        u_new = u - res / slope if slope < 0.0 else 0.5 * (u_lo + u_hi)
        if not (u_lo <= u_new <= u_hi):
            u_new = 0.5 * (u_lo + u_hi)
        if abs(u_new - u) < 1e-12 or u_hi - u_lo < 1e-12:
            u = u_new
            break
        u = u_new
    return s0 + u * h, hi


#: entries of a row of the per-interval coefficient table of `fractions`
_S0, _Y0, _H, _KIND, _C1, _C2, _C3, _C4, _C5, _INV_DY, _G1, _G2, _G3, _G4, _G5, _S1 = range(16)
_N_COEF = 16
#: kinds of interval: both samples at one sigma or one ln R (a step of F), the plain
#: iteration only, the inverse guess and two Newton steps first
_FLAT, _PLAIN, _GUESSED = 0.0, 1.0, 2.0
#: kinds of query that need no interval: inside the final disc, before the first sample,
#: beyond the last
_INSIDE_END, _BEFORE, _BEYOND = -1, -2, -3


@kernel_jit
def _bracketed_newton(d, c1, c2, c3, c4, c5, u):
    """Root in [0, 1] of d + c1 u + ... + c5 u^5 (falling): the iteration of `_sigma_at` from `u`."""
    u_lo = 0.0
    u_hi = 1.0
    for _ in range(60):
        res = d + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))))
        slope = c1 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)))
        if res > 0.0:
            u_lo = u
        else:
            u_hi = u
        u_new = u - res / slope if slope < 0.0 else 0.5 * (u_lo + u_hi)
        if not (u_lo <= u_new <= u_hi):
            u_new = 0.5 * (u_lo + u_hi)
        if abs(u_new - u) < 1e-12 or u_hi - u_lo < 1e-12:
            return u_new
        u = u_new
    return u


@kernel_jit_inline  # once per interval: a call would cost more than the arithmetic
def _interval_coefficients(c, log_volume, rho, slope, curvature, hi):
    """Fill row `c` for the sample interval [hi - 1, hi]: the quintic of ln R - ln R(hi - 1) in u.

    With u = (sigma - s0) / h, the Hermite interpolant is y0 + c1 u + ... + c5 u^5. Where ln R
    falls at both ends at slopes within a factor 20 of the chord's, the inverse interpolant
    u(t) of t = (y0 - y) / (y0 - y1), a quintic Hermite from the inverse function's first two
    derivatives at t = 0 and 1, is stored too (coefficients g1..g5).
    """
    a = hi - 1
    # sigma = -ln V and drho/dsigma = -dlnR/dlnV: the negations are exact, so these are the
    # sample table's values to the bit
    s0 = -log_volume[a]
    y0 = rho[a]
    y1 = rho[hi]
    h = -log_volume[hi] - s0
    c[_S0] = s0
    c[_Y0] = y0
    c[_H] = h
    c[_S1] = -log_volume[hi]
    if h <= 0.0 or y0 == y1:
        c[_KIND] = _FLAT
        c[_C1] = y1
        return
    dy = y1 - y0
    hd0 = h * -slope[a]
    hd1 = h * -slope[hi]
    hh = h * h
    hs0 = hh * curvature[a]
    hs1 = hh * curvature[hi]
    c[_C1] = hd0
    c[_C2] = 0.5 * hs0
    c[_C3] = 10.0 * dy - 6.0 * hd0 - 4.0 * hd1 - 1.5 * hs0 + 0.5 * hs1
    c[_C4] = -15.0 * dy + 8.0 * hd0 + 7.0 * hd1 + 1.5 * hs0 - hs1
    c[_C5] = 6.0 * dy - 3.0 * hd0 - 3.0 * hd1 - 0.5 * hs0 + 0.5 * hs1
    fall = -dy
    c[_INV_DY] = 1.0 / fall
    if not (0.05 * fall < -hd0 < 20.0 * fall and 0.05 * fall < -hd1 < 20.0 * fall):
        c[_KIND] = _PLAIN
        return
    # du/dt and d2u/dt2 of the inverse at both ends, from dt/du = -h drho / fall and
    # d2t/du2 = -h^2 d2rho / fall
    ua = fall / -hd0
    ub = fall / -hd1
    uaa = (hs0 / fall) * ua * ua * ua
    ubb = (hs1 / fall) * ub * ub * ub
    c[_G1] = ua
    c[_G2] = 0.5 * uaa
    c[_G3] = 10.0 - 6.0 * ua - 4.0 * ub - 1.5 * uaa + 0.5 * ubb
    c[_G4] = -15.0 + 8.0 * ua + 7.0 * ub + 1.5 * uaa - ubb
    c[_G5] = 6.0 - 3.0 * ua - 3.0 * ub - 0.5 * uaa + 0.5 * ubb
    c[_KIND] = _GUESSED


def fractions(log_volume, rho, slope, curvature, radii):
    """Solute fraction deposited inside each radius, F(r) = 2 sqrt(V*) - V*, from a run's samples.

    Per sample: `log_volume` ln V, `rho` ln R, `slope` d ln R / d ln V and `curvature`
    d2 ln R / d (ln V)2 (the Dataset's ``dlnR_dlnV`` and ``d2lnR_dlnV2``), float arrays.
    `radii` (R0) is a 1-D float array, in any order (increasing is fastest). Agrees with
    `fraction_inside_reference` to round-off.
    """
    return _fractions(log_volume, rho, slope, curvature, radii, log_radii(radii, rho))


def log_radii(radii, rho):
    """The logarithms `fractions` reads: ln r, and any value inside the final disc (where ln R is below `rho[-1]`)."""
    # numpy's vectorised logarithm takes 1 ns a radius, the compiled loop's 9 ns; radii
    # inside the final disc (the first branch of `_fractions`) need none
    clipped = np.maximum(radii, math.exp(rho[-1]))
    return np.log(clipped, out=clipped)


@kernel_jit
def _fractions(log_volume, rho, slope, curvature, radii, log_radii):
    """`fractions`, given the logarithms of the radii (any value for those inside the final disc)."""
    out = np.empty(radii.size)
    _fractions_into(out, log_volume, rho, slope, curvature, radii, log_radii)
    return out


@kernel_jit
def annulus_means(log_volume, rho, slope, curvature, edges, log_edges):
    """Mean deposit density and mid radius of each annulus between increasing `edges`, in one pass.

    Row 0: (F(e1) - F(e0)) / (pi (e1^2 - e0^2)), row 1: (e1 + e0) / 2, by the operations
    (in the same order) of `reduced.contract.profile_from_cumulative` on `fractions`' F, so
    the same values to the bit.
    """
    m = edges.size
    inside = np.empty(m)
    _fractions_into(inside, log_volume, rho, slope, curvature, edges, log_edges)
    out = np.empty((2, m - 1))
    for i in range(m - 1):
        low = edges[i]
        high = edges[i + 1]
        out[0, i] = (inside[i + 1] - inside[i]) / (math.pi * (high * high - low * low))
        out[1, i] = 0.5 * (high + low)
    return out


@kernel_jit
def _fractions_into(out, log_volume, rho, slope, curvature, radii, log_radii):
    """Fill `out` with `fractions` of `radii`: find each radius's interval, solve for V* there, then F."""
    n = rho.size
    r_end = math.exp(rho[n - 1])
    v_end = math.exp(log_volume[n - 1])
    interval = np.empty(radii.size, np.int64)
    coef = np.empty((n, _N_COEF))
    _locate_intervals(interval, coef, log_volume, rho, slope, curvature, radii, log_radii, r_end)
    _solve_intervals(out, interval, coef, log_radii)
    _fractions_from_volumes(out, interval, radii, r_end, 2.0 * math.sqrt(v_end) - v_end)


@kernel_jit_inline
def _locate_intervals(interval, coef, log_volume, rho, slope, curvature, radii, target, r_end):
    """The interval of each radius, as `_sigma_at` finds it, and the coefficients of every interval used."""
    n = rho.size
    filled = np.zeros(n, np.bool_)
    hint = n - 1
    for i in range(radii.size):  # the interval of each radius, as `_sigma_at` finds it
        y = target[i]
        if radii[i] < r_end:
            interval[i] = _INSIDE_END
            continue
        if y >= rho[0]:
            interval[i] = _BEFORE
            continue
        if y < rho[n - 1]:
            interval[i] = _BEYOND
            continue
        hi = hint if 0 < hint < n and rho[hint] <= y else n - 1
        steps = 0
        while hi > 1 and rho[hi - 1] <= y and steps < 8:
            hi -= 1
            steps += 1
        if hi > 1 and rho[hi - 1] <= y:
            lo = 0
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if rho[mid] <= y:
                    hi = mid
                else:
                    lo = mid
        hint = hi
        interval[i] = hi
        if not filled[hi]:
            filled[hi] = True
            _interval_coefficients(coef[hi], log_volume, rho, slope, curvature, hi)


@kernel_jit_inline
def _solve_intervals(out, interval, coef, target):
    """sigma = -ln V* of each radius (not inside the line's end), into `out`."""
    for i in range(target.size):  # sigma = -ln V* of each radius, in `out`
        k = interval[i]
        if k == _INSIDE_END:
            continue
        if k == _BEFORE:
            sig = 0.0
        elif k == _BEYOND:
            sig = np.inf
        else:
            c = coef[k]
            kind = c[_KIND]
            y = target[i]
            if kind == _FLAT:
                sig = c[_S1] if c[_C1] <= y else c[_S0]
            else:
                d = c[_Y0] - y
                t = d * c[_INV_DY]
                c1 = c[_C1]
                c2 = c[_C2]
                c3 = c[_C3]
                c4 = c[_C4]
                c5 = c[_C5]
                converged = False
                if kind == _GUESSED:
                    # Estrin's scheme: shorter dependency chains than Horner's
                    t2 = t * t
                    u0 = t * ((c[_G1] + c[_G2] * t) + t2 * ((c[_G3] + c[_G4] * t) + t2 * c[_G5]))
                    uu = u0 * u0
                    res = d + u0 * ((c1 + c2 * u0) + uu * ((c3 + c4 * u0) + uu * c5))
                    slope = (c1 + 2.0 * c2 * u0) + uu * ((3.0 * c3 + 4.0 * c4 * u0) + uu * 5.0 * c5)
                    u1 = u0 - res / slope
                    uu = u1 * u1
                    res = d + u1 * ((c1 + c2 * u1) + uu * ((c3 + c4 * u1) + uu * c5))
                    slope = (c1 + 2.0 * c2 * u1) + uu * ((3.0 * c3 + 4.0 * c4 * u1) + uu * 5.0 * c5)
                    u = u1 - res / slope
                    # the plain iteration stops after a step below 1e-12 and keeps its result
                    converged = abs(u - u1) < 1e-12 and 0.0 <= u <= 1.0 and slope < 0.0
                if not converged:
                    u = _bracketed_newton(d, c1, c2, c3, c4, c5, t)
                sig = c[_S0] + u * c[_H]
        out[i] = sig


@kernel_jit_inline
def _fractions_from_volumes(out, interval, radii, r_end, rest):
    """F = 2 sqrt(V*) - V* of each radius from its sigma in `out`, and the dried spot's share inside r_end."""
    # the exponentials in a pass of their own: calls to exp inside the Newton pass keep the
    # processor from overlapping as many radii (3 us of 28 for a 1000-bin profile)
    for i in range(radii.size):
        if interval[i] == _INSIDE_END:
            r = radii[i]
            out[i] = rest * (r / r_end) ** 2
        else:
            root = math.exp(-0.5 * out[i])  # sqrt(V*): one exponential, no square root
            out[i] = 2.0 * root - root * root


@kernel_jit
def fraction_inside(table, radii):
    """Solute fraction deposited inside each radius: F(r) = 2 sqrt(V*) - V* (see deposit.py).

    Radii below the final wetted radius get the undeposited remainder spread uniformly over
    the final disc, so F(0) = 0. `fractions` on the table's columns.
    """
    log_radii = np.empty(radii.size)
    r_end = math.exp(table[-1, COL_RHO])
    for i in range(radii.size):
        log_radii[i] = math.log(max(radii[i], r_end))
    log_volume = -table[:, COL_SIGMA]
    slope = -table[:, COL_DRHO]
    return _fractions(log_volume, table[:, COL_RHO], slope, table[:, COL_D2RHO], radii, log_radii)


@kernel_jit
def fraction_inside_reference(table, radii):
    """`fraction_inside` the plain way, one bracketed Newton inversion of `hermite5` per radius.

    The reference of the fast path (the tests compare the two); F(r) = 2 sqrt(V*) - V*.

    Radii below the final wetted radius get the undeposited remainder spread uniformly over
    the final disc, so F(0) = 0.
    """
    n = table.shape[0]
    r_end = math.exp(table[n - 1, COL_RHO])
    v_end = math.exp(-table[n - 1, COL_SIGMA])
    rest = 2.0 * math.sqrt(v_end) - v_end
    out = np.empty(radii.size)
    hint = n - 1
    for i in range(radii.size):
        r = radii[i]
        if r < r_end:
            out[i] = rest * (r / r_end) ** 2
            continue
        sigma, hint = _sigma_at(table, math.log(r), hint)
        v_star = math.exp(-sigma)
        out[i] = 2.0 * math.sqrt(v_star) - v_star
    return out
