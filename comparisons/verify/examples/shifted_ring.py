"""A deliberately wrong model: the reduced model with its second ring 1 % of R0 further out.

The suite must fail it on every case that checks where the second ring lies (ring radii,
Delta L) and pass it where there is no second ring (the pinned drop, theta_R = 0 and
theta_R = theta_e): a check of the checks.
"""

from __future__ import annotations

from reduced.contract import stick_phases

from ..models import reduced_model

SHIFT = 0.01  # R0


def simulate(scene, resolution: float = 1.0):
    """`reduced_model` with the contact radius of the second stick phase moved out by `SHIFT`."""
    ds = reduced_model(scene, resolution)
    first, last = stick_phases(ds["state"].values)
    if first.size < 2:
        return ds
    radius = ds["contact_radius"].values.copy()
    radius[first[1] : last[1] + 1] += SHIFT
    return ds.assign(contact_radius=ds["contact_radius"].copy(data=radius))


simulate.model_class = "cap"
