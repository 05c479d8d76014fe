"""The deposit as annulus means, built from any model's cumulative deposit F(r)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .build import make_dataarray
from .validation import check_radii


def profile_from_cumulative(fraction_inside, edges) -> xr.DataArray:
    """Annulus-mean deposit density from a model's cumulative deposit F(r).

    `fraction_inside(radii)` returns the solute fraction deposited inside each radius; every
    model's `deposit_profile` is this function over its own F, so all share names,
    coordinates and normalisation and compare by subtraction.
    """
    if np.iscomplexobj(np.asarray(edges)):
        raise ValueError("edges must be real radii (in units of R0)")
    edges = check_radii(edges, "edges")
    if edges.ndim != 1 or edges.size < 2:
        raise ValueError(f"edges must be a 1-D sequence of at least 2 radii, got shape {edges.shape}")
    if np.any(np.diff(edges) <= 0):
        raise ValueError("edges must increase strictly")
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
