"""The deposit as annulus means, built from any model's cumulative deposit F(r)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .build import make_dataarray
from .validation import check_radii

#: the most bin edges of a profile (80 MB of radii), and the largest radius (R0) one may have
MAX_EDGES = 10**7
MAX_RADIUS = 1e6


def profile_from_cumulative(fraction_inside, edges) -> xr.DataArray:
    """Annulus-mean deposit density from a model's cumulative deposit F(r).

    `fraction_inside(radii)` returns the solute fraction deposited inside each radius; every
    model's `deposit_profile` is this function over its own F, so all share names,
    coordinates and normalisation and compare by subtraction.
    """
    if np.iscomplexobj(np.asarray(edges)):
        raise ValueError("edges must be real radii (in units of R0)")
    edges = check_radii(edges, "edges")
    if edges.ndim != 1 or not 2 <= edges.size <= MAX_EDGES:
        raise ValueError(f"edges must be a 1-D sequence of 2 to {MAX_EDGES:.0e} radii, got shape {edges.shape}")
    if np.any(np.diff(edges) <= 0):
        raise ValueError("edges must increase strictly")
    if edges[-1] > MAX_RADIUS:
        raise ValueError(f"edges must not exceed {MAX_RADIUS:g} R0 (the deposit lies within R0); got {edges[-1]:g}")
    inside = fraction_inside(edges)
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    mu = np.diff(inside) / area
    r = ("r",)
    return make_dataarray(
        "deposit_density",
        (r, mu, {"units": "1/R0^2", "long_name": "deposit density, initial solute mass per area (annulus mean)"}),
        {
            "radius": (r, 0.5 * (edges[1:] + edges[:-1]), {"units": "R0", "long_name": "annulus mid radius"}),
            "r_edge_low": (r, edges[:-1], {"units": "R0", "long_name": "annulus inner radius"}),
            "r_edge_high": (r, edges[1:], {"units": "R0", "long_name": "annulus outer radius"}),
        },
    )
