"""The forward model of the fit: a scene's outermost ring radii, as a photograph shows them.

A measured ring is compared with one of two model radii: where the line pinned (the ring's
outer edge, "pin"), or the mean radius of the solute laid down while the line was stuck
("centroid"), which lies between the depinning and the pinning radius.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kernel
from ..contract import Outcome, Scene, stick_phases
from ..numerics import Numerics
from ..simulate import run_kernel

RING_POSITIONS = ("centroid", "pin")
#: the radius of a ring when the model run failed (as if the model ring sat at r = 0)
FAILED_RING = 0.0
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


def model_rings(scene: Scene, numerics: Numerics, rings: int, position: str = "centroid") -> tuple:
    """(positions, count, R_S, outcome, usable): the outermost `rings` rings of a run (R0).

    `position` "pin" is where the line pinned (the ring's outer edge); "centroid" is the
    mean radius of the solute laid down during the stick phase, between the depinning and
    the pinning radius (the same as "pin" for a pinned line). A model with fewer rings is
    padded with R_S (so a vanishing ring moves continuously onto the solid circle). A run
    stopped by ``numerics.max_events`` is used if its first `rings` stick phases are
    complete: the fit caps the events so that it never integrates the rings it does not
    need (near theta_e a drop has thousands). A failed run is not usable and gives radii 0.
    """
    table, info = run_kernel(scene, numerics)
    outcome = Outcome(int(info[kernel.I_OUTCOME]))
    first, last = stick_phases(table[:, kernel.COL_STATE])
    complete = first.size - int(outcome is Outcome.MAX_EVENTS)  # the last may be cut short
    positions = np.full(rings, FAILED_RING)
    if not (outcome.succeeded or (outcome is Outcome.MAX_EVENTS and complete >= rings)):
        return positions, complete, math.nan, outcome, False
    r_pin = np.exp(table[first[:complete], kernel.COL_RHO])
    # the padding: the accumulation limit where the run found one, else the innermost ring
    r_s = float(info[kernel.I_R_ACC])
    if math.isnan(r_s):
        r_s = float(r_pin[-1]) if r_pin.size else FAILED_RING
    used = min(rings, r_pin.size)
    positions[:] = r_s
    positions[:used] = r_pin[:used]
    if position == "centroid" and used:
        r_depin = np.exp(table[last[:used], kernel.COL_RHO])
        positions[:used] = solute_centroids(table, r_depin, r_pin[:used])
    return positions, complete, r_s, outcome, True


def solute_centroids(table: np.ndarray, r_depin: np.ndarray, r_pin: np.ndarray) -> np.ndarray:
    """Mean radius of the solute laid down between each depinning and pinning radius (R0).

    With F(r) the fraction of the solute deposited inside r (`kernel.fraction_inside`),

        mean radius = R_pin - int_{R_depin}^{R_pin} (F(r) - F(R_depin)) / (F(R_pin) - F(R_depin)) dr,

    by 8-point Gauss-Legendre quadrature; a ring narrower than 1e-12 R_pin is at R_pin.
    """
    centroids = r_pin.copy()
    width = r_pin - r_depin
    wide = np.flatnonzero(width > 1e-12 * r_pin)
    if not wide.size:
        return centroids
    half = 0.5 * width[wide, None]
    nodes = r_depin[wide, None] + half * (1.0 + _GAUSS_NODES[None, :])
    ends = np.concatenate([nodes, r_depin[wide, None], r_pin[wide, None]], axis=1)
    order = np.argsort(ends, axis=None)  # the inversion is fastest on increasing radii
    flat = np.empty(ends.size)
    flat[order] = kernel.fraction_inside(table, ends.ravel()[order])
    values = flat.reshape(ends.shape)
    inside = (values[:, :-2] - values[:, -2:-1]) / (values[:, -1:] - values[:, -2:-1])
    centroids[wide] = r_pin[wide] - half[:, 0] * (inside @ _GAUSS_WEIGHTS)
    return centroids
