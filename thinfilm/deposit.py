"""The thin film's deposit as annulus means, in the form of `reduced.deposit_profile`."""

from __future__ import annotations

import numpy as np
import xarray as xr

from reduced.dataset import make_dataarray


def cumulative_deposit(ds: xr.Dataset, radii) -> np.ndarray:
    """Fraction of the initial solute deposited inside each radius (units of R0).

    The film's deposit is a density held constant on each substrate bin of the dataset
    (variable ``deposit`` on ``bin``), so the mass inside r grows like r^2 within a bin.
    """
    radii = np.asarray(radii, dtype=float)
    if radii.size and not (np.isfinite(radii.max()) and radii.min() >= 0):  # NaN fails too
        raise ValueError("radii must be finite and >= 0 (in units of R0)")
    centres = ds["r_deposit"].values
    width = centres[1] - centres[0]
    edges = np.concatenate([centres - 0.5 * width, [centres[-1] + 0.5 * width]])
    edges[0] = 0.0
    density = ds["deposit"].values
    mass = np.concatenate([[0.0], np.cumsum(density * np.pi * np.diff(edges**2))])
    r = np.clip(radii.ravel(), 0.0, edges[-1])
    k = np.clip(np.searchsorted(edges, r, side="right") - 1, 0, density.size - 1)
    inside = mass[k] + density[k] * np.pi * (r**2 - edges[k] ** 2)
    return inside.reshape(radii.shape)


def deposit_profile(ds: xr.Dataset, edges) -> xr.DataArray:
    """Mean deposit density on the annuli between the bin edges (radii in units of R0).

    Same normalisation, names and coordinates as `reduced.deposit_profile`: the integral
    over the substrate is the initial solute mass, so the two models compare by
    subtraction. The film's own bins (width 1/n_cells) set the resolution: annuli
    narrower than a bin see that bin's mean.
    """
    edges = np.asarray(edges, dtype=float)
    if edges.ndim != 1 or edges.size < 2:
        raise ValueError(f"edges must be a 1-D sequence of at least 2 radii, got shape {edges.shape}")
    if np.any(np.diff(edges) <= 0):
        raise ValueError("edges must increase strictly")
    inside = cumulative_deposit(ds, edges)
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
