"""Inversion of a run's sample table: the volume at which the line passes a radius, and the deposit.

Between stored samples ln R is the quintic Hermite interpolant (`hermite5`) of the samples'
values and first two derivatives (columns COL_RHO, COL_DRHO, COL_D2RHO over COL_SIGMA), the
same interpolant the event location uses for its first guess.
"""

from __future__ import annotations

import math

import numpy as np

from ._layout import COL_D2RHO, COL_DRHO, COL_RHO, COL_SIGMA, kernel_jit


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


@kernel_jit
def fraction_inside(table, radii):
    """Solute fraction deposited inside each radius: F(r) = 2 sqrt(V*) - V* (see deposit.py).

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
