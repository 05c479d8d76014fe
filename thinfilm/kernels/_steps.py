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
def _spread(substrate, amount, a, b):
    """Add `amount` spread evenly over the radii between a and b (R0) to the equal bins
    of `substrate` over [0, 1] (a point if they coincide)."""
    n_bins = substrate.shape[0]
    lo = min(a, b)
    hi = max(a, b)
    if hi - lo < 1e-12:
        substrate[max(0, min(n_bins - 1, int(lo * n_bins)))] += amount
        return
    first = max(0, int(lo * n_bins))
    last = min(n_bins - 1, int(hi * n_bins))
    for k in range(first, last + 1):
        overlap = min((k + 1.0) / n_bins, hi) - max(k / n_bins, lo)
        if overlap > 0.0:
            substrate[k] += amount * overlap / (hi - lo)


@njit(cache=True)
def dry_edges(z, cell_factor, xi_face, radius, cutoff):
    """Each cell's dry fraction f_i, where its film, linear between the face heights (the
    centre cell's own at the axis, 0 at the line), crosses the cut-off (xi; the cell's
    middle where it does not), and whether its outer part is the dry one.

    The same dry fractions as the right-hand side's (`thinfilm.kernels.evaluate`)."""
    n = cell_factor.shape[0]
    r2 = radius * radius
    dry = np.zeros(n)
    edge = np.empty(n)
    outer_dry = np.ones(n, dtype=np.bool_)
    h_inner = z[0] * cell_factor[0] / r2
    for i in range(n):
        h = z[2 * i] * cell_factor[i] / r2
        inner = h if i == 0 else 0.5 * (h_inner + h)
        outer = 0.0 if i == n - 1 else 0.5 * (h + z[2 * i + 2] * cell_factor[i + 1] / r2)
        h_inner = h
        dxi = xi_face[i + 1] - xi_face[i]
        edge[i] = xi_face[i] + 0.5 * dxi
        if not cutoff > 0.0:
            continue
        if inner <= cutoff and outer <= cutoff:
            dry[i] = 1.0
        elif inner >= cutoff and outer >= cutoff:
            dry[i] = 0.0
        elif inner > cutoff:  # the outer part is dry
            dry[i] = (cutoff - outer) / (inner - outer)
            edge[i] = xi_face[i] + (1.0 - dry[i]) * dxi
        else:  # the inner part is dry
            dry[i] = (cutoff - inner) / (outer - inner)
            edge[i] = xi_face[i + 1] - (1.0 - dry[i]) * dxi
            outer_dry[i] = False
    return dry, edge, outer_dry


@njit(cache=True)
def deposited_share(y, cell_factor, xi_face, cutoff, nz):
    """The solute on the substrate of state y (initial mass): D and the solute the cells
    hold in their dry fractions, sum f_i m_i, which is on the substrate already.

    A cell's solute is its content spread evenly over the cell; the share f_i of it in the
    dry part (the film, linear between the face heights, thinner than the cut-off) is
    where the dry edge has overtaken it. So the deposit follows the edge smoothly as it
    crosses a cell, instead of coming in a lump as the edge enters one (a drain of the
    whole cell at a rate ~ f_i had the deposited fraction turn with the grid). The dry
    fractions are those of the right-hand side (`dry_edges`, `thinfilm.kernels.evaluate`)."""
    n = cell_factor.shape[0]
    dry = dry_edges(y[:nz], cell_factor, xi_face, y[nz], cutoff)[0]
    total = y[nz + 3]
    for i in range(n - 1):
        total += dry[i] * y[2 * i + 1]
    return total


@njit(cache=True)
def _edge_at(i, dry, edge, outer_dry, xi_face):
    """Where the dry edge of cell i is (xi), for a cell partly dry, or wet or dry throughout
    with the edge's side `outer_dry[i]`: a wet cell's edge is at the face towards its dry
    side, a dry cell's at the face towards its wet side."""
    if 0.0 < dry[i] < 1.0:
        return edge[i]
    at_inner = (dry[i] == 1.0) == outer_dry[i]
    return xi_face[i] if at_inner else xi_face[i + 1]


#: how close in density a ledger entry must be to the last one to be joined to it
LEDGER_JOIN = 0.05


@njit(cache=True)
def _lay_cell(substrate, ledger, depth, i, amount, a, b):
    """Lay a cell's `amount` over the radii a .. b, and note it on the cell's ledger.

    An entry that continues the last one (the edge swept on from where it stopped) at a
    density within `LEDGER_JOIN` of it is joined to it: a take-back spread evenly over the
    two is then within that of what they laid. A full ledger first joins its two oldest
    entries (taken back last), so that the recent ones, taken back first, stay exact."""
    _spread(substrate, amount, a, b)
    lo, hi = min(a, b), max(a, b)
    k = depth[i]
    if k > 0 and hi - lo > 1e-12:
        top_lo, top_hi, top_amount = ledger[i, k - 1, 0], ledger[i, k - 1, 1], ledger[i, k - 1, 2]
        width = top_hi - top_lo
        if width > 1e-12 and (abs(top_hi - lo) < 1e-12 or abs(top_lo - hi) < 1e-12):
            density, top_density = amount / (hi - lo), top_amount / width
            if abs(density - top_density) <= LEDGER_JOIN * max(density, top_density):
                ledger[i, k - 1, 0] = min(top_lo, lo)
                ledger[i, k - 1, 1] = max(top_hi, hi)
                ledger[i, k - 1, 2] = top_amount + amount
                return
    if k == ledger.shape[1]:
        ledger[i, 0, 0] = min(ledger[i, 0, 0], ledger[i, 1, 0])
        ledger[i, 0, 1] = max(ledger[i, 0, 1], ledger[i, 1, 1])
        ledger[i, 0, 2] += ledger[i, 1, 2]
        for m in range(1, k - 1):
            ledger[i, m, :] = ledger[i, m + 1, :]
        k -= 1
    ledger[i, k, 0] = lo
    ledger[i, k, 1] = hi
    ledger[i, k, 2] = amount
    depth[i] = k + 1


@njit(cache=True)
def _take_back(substrate, ledger, depth, i, amount, a, b):
    """Take `amount` (> 0) back from what cell i laid, last laid first, from where it was
    laid; what the ledger does not hold, off the radii a .. b."""
    while amount > 0.0 and depth[i] > 0:
        k = depth[i] - 1
        taken = min(amount, ledger[i, k, 2])
        _spread(substrate, -taken, ledger[i, k, 0], ledger[i, k, 1])
        ledger[i, k, 2] -= taken
        amount -= taken
        if not ledger[i, k, 2] > 0.0:
            depth[i] = k
    if amount > 0.0:
        _spread(substrate, -amount, a, b)


@njit(cache=True)
def lay_in_place(substrate, z, cell_factor, xi_face, radius, cutoff, wet, ledger, depth):
    """Lay each cell's solute where it is: the share in its dry part (``wet`` False, noted
    on the cells' ledgers, `lay_step`) or in its wet part (True), spread evenly over that
    part (the film linear between the face heights, `dry_edges`). The dry parts at the
    start of a run; the wet parts at its end, what the film still holds drying in place."""
    n = cell_factor.shape[0]
    dry, edge, outer_dry = dry_edges(z, cell_factor, xi_face, radius, cutoff)
    for i in range(n - 1):
        share = (1.0 - dry[i]) if wet else dry[i]
        if share == 0.0:
            continue
        inner, outer = xi_face[i], xi_face[i + 1]
        if 0.0 < dry[i] < 1.0:
            if outer_dry[i] == wet:  # the inner part
                outer = edge[i]
            else:
                inner = edge[i]
        if wet:
            _spread(substrate, share * z[2 * i + 1], inner * radius, outer * radius)
        else:
            _lay_cell(substrate, ledger, depth, i, share * z[2 * i + 1], inner * radius, outer * radius)


@njit(cache=True)
def lay_step(
    substrate, rates_old, rates_new, at_old, at_new, z_old, z_new, deposit_old, deposit_new,
    cell_factor, xi_face, cutoff, radius_old, radius_new, ledger, depth,
):  # fmt: skip
    """Lay on `substrate` the growth of the deposited solute, D + sum f_i m_i, over a part
    of a step from the state (z_old, D = deposit_old, R = radius_old) to (z_new,
    deposit_new, radius_new), where the dry edge laid it.

    - A cell partly dry at either end (or whose dry fraction changed) lays the change of
      its share in its dry part, f_i m_i, exactly, over the radii its dry edge swept
      (`dry_edges`; from the face it entered by, or to the face it left by). Each cell
      keeps a ledger of what it laid where (`ledger[i, k] = (from, to, amount)`, `depth`
      entries, its two oldest joined once full): a share that falls (the film thickening
      again, as a receding line's band does, or the cell's solute leaving through its dry
      edge) is taken back from there, the last laid first, so that the deposit never
      goes negative where the edge has since moved on.
    - A cell dry throughout at both ends holds solute that no longer flows, counted as
      deposited already: what it lost went to D, and is neither laid again nor taken off.
    - The rest of the growth of D, the solute the faces left on the substrate (and what a
      cell lost in the part of a step after it dried), is shared among the faces by the
      trapezoid of their deposition rates at the step's ends (rates_old, rates_new) and
      laid over the radii each face's place swept (at_old to at_new: the dry edge of the
      partly dry cell a face's flow leaves, the line cell's edge, or the face). A face that
      deposits at one end only is joined to the nearest place of a face depositing at the
      other: the edge moved from one cell to the next within the step.

    So each part of a step lays exactly what D + sum f_i m_i grew by, all of it along the
    dry edges' paths, and the parts add up to the step's. The cells' places are those of
    the states at the two ends; the mapped coordinate's motion is in the radii."""
    n_faces = at_old.shape[0]
    n = cell_factor.shape[0]
    dry_a, edge_a, outer_a = dry_edges(z_old, cell_factor, xi_face, radius_old, cutoff)
    dry_b, edge_b, outer_b = dry_edges(z_new, cell_factor, xi_face, radius_new, cutoff)
    rest = deposit_new - deposit_old
    for i in range(n - 1):
        m_a, m_b = z_old[2 * i + 1], z_new[2 * i + 1]
        if dry_a[i] == 1.0 and dry_b[i] == 1.0:
            rest += m_b - m_a  # its loss is in D: it was laid when the edge overtook it
            continue
        if dry_a[i] == 0.0 and dry_b[i] == 0.0:
            continue
        amount = dry_b[i] * m_b - dry_a[i] * m_a
        if amount == 0.0:
            continue
        if 0.0 < dry_b[i] < 1.0 or not 0.0 < dry_a[i] < 1.0:
            side = outer_b[i]
        else:
            side = outer_a[i]
        if not (0.0 < dry_a[i] < 1.0 or 0.0 < dry_b[i] < 1.0):
            # wet to dry (or back) within the step: over the whole cell
            a, b = xi_face[i] * radius_old, xi_face[i + 1] * radius_new
        else:
            outer_a[i] = side
            outer_b[i] = side
            a = _edge_at(i, dry_a, edge_a, outer_a, xi_face) * radius_old
            b = _edge_at(i, dry_b, edge_b, outer_b, xi_face) * radius_new
        if amount > 0.0:
            _lay_cell(substrate, ledger, depth, i, amount, a, b)
        else:
            _take_back(substrate, ledger, depth, i, -amount, a, b)
    # the faces' deposits: trapezoidal shares, each over the radii its place swept
    total = 0.0
    for j in range(n_faces):
        weight = 0.5 * (rates_old[j] + rates_new[j])
        if weight > 0.0:
            total += weight
    if not total > 0.0:
        if rest != 0.0:  # nothing flows anywhere: the part's deposit (if any) goes to the line
            _spread(substrate, rest, radius_old, radius_new)
        return
    for j in range(n_faces):
        weight = 0.5 * (rates_old[j] + rates_new[j])
        if not weight > 0.0:
            continue
        start = at_old[j]
        end = at_new[j]
        if not rates_old[j] > 0.0:
            start = _nearest(at_old, rates_old, at_new[j])
        elif not rates_new[j] > 0.0:
            end = _nearest(at_new, rates_new, at_old[j])
        _spread(substrate, rest * weight / total, start * radius_old, end * radius_new)


@njit(cache=True)
def _nearest(places, rates, xi):
    """The place of the depositing face (rate > 0) nearest to xi, or xi if none deposits."""
    best = xi
    distance = math.inf
    for j in range(places.shape[0]):
        if rates[j] > 0.0 and abs(places[j] - xi) < distance:
            distance = abs(places[j] - xi)
            best = places[j]
    return best


@njit(cache=True)
def error_norm(y, y_new, k1, k2, h, rtol, atol, nz, line_weight, dry, cell_factor, xi_face, cutoff):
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
    n_cells = 1600 on the pinned drop.

    The deposit is controlled as a whole instead: the deposited share of the solute (D
    and the cells' dry shares, `deposited_share`) enters on its own, to rtol of all the
    solute (which is 1; relative to itself it would hold the first, tiny deposits far
    tighter than anything else and cost 2-3.6x the steps). Without it nothing held the
    time error of the solute being laid: on the pinned drop (n_cells = 200, V = 0.25) the
    deposited fraction moved by -2.7e-5, +9.9e-6, -7.6e-6 from rtol 1e-5 to 1e-8, a floor
    that did not fall with rtol; with it by -3.9e-6, -6.6e-7, -4.9e-8, at 459 steps
    instead of 435 at rtol 1e-5. A cutoff of 0 leaves it out (no dry edge, or a method
    whose estimate a kink in time misleads)."""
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
    if cutoff > 0.0:
        # the deposited share of the solute, to rtol of all of it (which is 1): the
        # embedded solution is y_new less the error estimate 0.5 h (k1 + k2)
        low = y_new - 0.5 * h * (k1 + k2)
        high = deposited_share(y_new, cell_factor, xi_face, cutoff, nz)
        e = abs(high - deposited_share(low, cell_factor, xi_face, cutoff, nz)) / (atol + rtol)
        if not e <= norm:
            norm = e if not math.isnan(norm) else norm
    return norm if math.isfinite(norm) else math.inf
