"""Compiled checks and bookkeeping of each step: error norm, admissibility, the thickest
face (the end-of-drying event) and laying the step's deposit on the substrate."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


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
def lay_faces(substrate, positions_old, positions_new, weights, amount, radius_old, radius_new):
    """Share `amount` among the sources (faces and cells) by `weights` and spread each share
    evenly over the radii it swept, from xi_old R_old to xi_new R_new (its mapped positions
    at the two ends), on the equal bins of `substrate` over [0, 1]."""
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
            a = positions_old[j] * radius_old
            b = positions_new[j] * radius_new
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
def lay_step(
    substrate, rates_old, rates_new, at_old, at_new, deposit_from, deposit_to, dry_old, dry_new,
    solute_laid, solute, amount, radius_old, radius_new,
):  # fmt: skip
    """Lay `amount`, the growth of D over a part of a step, on `substrate`.

    Sources: the n + 1 faces, then the n cells (rates at the step's ends, rates_old and
    rates_new; a face's deposit is left at at_old and at_new there, the one end's place
    where it is off at the other; a cell's over the cell, deposit_from to deposit_to). A
    cell dry throughout at both ends (dry fraction 1) holds solute that does not flow: it
    lays what it lost, solute_laid - solute, over its annulus (exactly, where the rates'
    trapezoid would misplace a fast decay). The rest is shared by the trapezoid of the
    other rates (`lay_faces`). Each part of a step is laid alike, so that the parts add up
    to the step's: D interpolated inside a step need not grow monotonically, and what one
    part lays too much the next takes back."""
    n_faces = at_old.shape[0]
    n_cells = dry_old.shape[0]
    weights = 0.5 * (rates_old + rates_new)
    drained = np.zeros_like(weights)
    laid_by_cells = 0.0
    for i in range(n_cells - 1):
        if dry_old[i] == 1.0 and dry_new[i] == 1.0:
            weights[n_faces + i] = 0.0
            lost = solute_laid[i] - solute[i]
            if lost > 0.0:
                drained[n_faces + i] = lost
                laid_by_cells += lost
    if laid_by_cells > 0.0:
        lay_faces(substrate, deposit_from, deposit_to, drained, laid_by_cells, radius_old, radius_new)
    start = deposit_from.copy()
    end = deposit_to.copy()
    for j in range(n_faces):
        start[j] = at_old[j] if rates_old[j] > 0.0 else at_new[j]
        end[j] = at_new[j] if rates_new[j] > 0.0 else at_old[j]
    lay_faces(substrate, start, end, weights, amount - laid_by_cells, radius_old, radius_new)


@njit(cache=True)
def error_norm(y, y_new, k1, k2, h, rtol, atol, nz, line_weight, dry):
    """Scaled error of a ROS2 step (embedded first-order solution y + h k1): RMS over
    the cells, and R and V (indices nz, nz + 1) each on their own times line_weight.

    The solute of a cell that is partly dry (dry fraction > 0), or within three cells
    inside one (the reach of the solute flux's stencil: the dry edge's kink reaches it
    through the limited slopes), is left out: it is being laid down, fast (the step need not
    follow that decay, which the L-stable method damps), and what matters of it, the
    solute carried in and the deposit, is conserved exactly and controlled in the wet
    cells upstream. The onset of that decay is a kink in time (the dry fraction starts
    linearly as the edge enters the cell) whose size grows with the number of cells:
    held in the norm, the cells inside the edge rejected 22 % of the steps at
    n_cells = 1600 on the pinned drop."""
    total = 0.0
    n = dry.shape[0]
    for i in range(nz):
        if i % 2 == 1:
            cell = i // 2
            if dry[cell] > 0.0:
                continue
            near_edge = False
            for k in range(cell + 1, min(cell + 4, n - 1)):
                near_edge = near_edge or dry[k] > 0.0
            if near_edge:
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
