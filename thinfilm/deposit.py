"""The thin film's deposit as annulus means, in the form of `reduced.deposit_profile`."""

from __future__ import annotations

import numpy as np
import xarray as xr

from reduced.contract import check_radii, profile_from_cumulative


def cumulative_deposit(ds: xr.Dataset, radii) -> np.ndarray:
    """Fraction of the initial solute deposited inside each radius (units of R0).

    The film's deposit is a density held constant on each substrate bin of the dataset
    (variable ``deposit`` on ``bin``), so the mass inside r grows like r^2 within a bin.
    """
    radii = check_radii(radii)
    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"ds must be a Dataset returned by thinfilm.simulate, got {type(ds).__name__}")
    if "r_deposit" not in ds.variables or "deposit" not in ds.variables:
        raise ValueError(
            f"ds has model={ds.attrs.get('model')!r} and no thin-film deposit (r_deposit, deposit): give a"
            " Dataset returned by thinfilm.simulate (reduced.deposit_profile is the reduced model's)"
        )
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
    return profile_from_cumulative(lambda radii: cumulative_deposit(ds, radii), edges)
