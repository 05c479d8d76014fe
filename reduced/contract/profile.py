"""The deposit as annulus means, built from any model's cumulative deposit F(r)."""

from __future__ import annotations

import numba
import numpy as np
import xarray as xr

from .build import make_dataarray
from .validation import check_radii

#: the most bin edges of a profile (80 MB of radii), and the largest radius (R0) one may have
MAX_EDGES = 10**7
MAX_RADIUS = 1e6


_R = ("r",)
_DENSITY_ATTRS = {"units": "1/R0^2", "long_name": "deposit density, initial solute mass per area (annulus mean)"}
_RADIUS_ATTRS = {"units": "R0", "long_name": "annulus mid radius"}
_LOW_ATTRS = {"units": "R0", "long_name": "annulus inner radius"}
_HIGH_ATTRS = {"units": "R0", "long_name": "annulus outer radius"}


def profile_from_cumulative(fraction_inside, edges) -> xr.DataArray:
    """Annulus-mean deposit density from a model's cumulative deposit F(r).

    `fraction_inside(radii)` returns the solute fraction deposited inside each radius (it
    gets the validated edges, a 1-D float array); every model's `deposit_profile` is this
    function over its own F (or `profile_from_annulus_means` over the same values), so all
    share names, coordinates and normalisation and compare by subtraction.
    """
    edges = _checked_edges(edges)
    inside = fraction_inside(edges)
    squares = edges**2
    area = np.pi * (squares[1:] - squares[:-1])
    mu = (inside[1:] - inside[:-1]) / area
    low = edges[:-1]
    high = edges[1:]
    return _profile(edges, mu, 0.5 * (high + low))


def profile_from_annulus_means(annulus_means, edges) -> xr.DataArray:
    """`profile_from_cumulative` for a model that computes the annulus means itself, in one pass.

    `annulus_means(edges)` gets the validated edges (a 1-D float array) and returns a
    (2, edges.size - 1) float array: the mean densities (F(e1) - F(e0)) / (pi (e1^2 - e0^2))
    and the mid radii (e1 + e0) / 2, computed as `profile_from_cumulative` computes them.
    """
    edges = _checked_edges(edges)
    means = annulus_means(edges)
    return _profile(edges, means[0], means[1])


def _profile(edges: np.ndarray, mu: np.ndarray, radius: np.ndarray) -> xr.DataArray:
    r = _R
    return make_dataarray(
        "deposit_density",
        (r, mu, _DENSITY_ATTRS),
        {
            "radius": (r, radius, _RADIUS_ATTRS),
            "r_edge_low": (r, edges[:-1], _LOW_ATTRS),
            "r_edge_high": (r, edges[1:], _HIGH_ATTRS),
        },
    )


@numba.njit(cache=True, nogil=True)
def _plain_edges(edges, max_radius):
    """Whether edges increase strictly (a NaN step fails) from >= 0 to <= `max_radius`, hence are finite: one pass."""
    if not (edges[0] >= 0.0 and edges[edges.size - 1] <= max_radius):
        return False
    for i in range(edges.size - 1):
        if not edges[i + 1] - edges[i] > 0.0:
            return False
    return True


def _checked_edges(edges) -> np.ndarray:
    """`edges` as a float array, or the ValueError that says what is wrong with them."""
    if type(edges) is np.ndarray and edges.dtype == np.float64 and edges.ndim == 1 and 2 <= edges.size <= MAX_EDGES:
        if _plain_edges(edges, MAX_RADIUS):
            return edges
    if np.iscomplexobj(np.asarray(edges)):
        raise ValueError("edges must be real radii (in units of R0)")
    edges = check_radii(edges, "edges")
    if edges.ndim != 1 or not 2 <= edges.size <= MAX_EDGES:
        raise ValueError(f"edges must be a 1-D sequence of 2 to {MAX_EDGES:.0e} radii, got shape {edges.shape}")
    if np.any(np.diff(edges) <= 0):
        raise ValueError("edges must increase strictly")
    if edges[-1] > MAX_RADIUS:
        raise ValueError(f"edges must not exceed {MAX_RADIUS:g} R0 (the deposit lies within R0); got {edges[-1]:g}")
    return edges
