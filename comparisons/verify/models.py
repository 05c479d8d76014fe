"""The project's two models under the protocol, with the ``resolution`` keyword.

`reduced.simulate` and `thinfilm.simulate` satisfy the protocol as they are; these wrap
them to map a refinement factor onto each model's numerics, and to give the reduced model
its exact deposit (Eq. 12 in closed form) in the layout the protocol reads:

- reduced: rtol = 1e-10 / resolution^8 (DOP853 is of order 8: the step size scales as
  1/resolution), at most 1e-2 and at least 1e-15; resolution 1 is the default numerics;
- thin film: n_cells = 100 resolution and rtol = 1e-5 / resolution^2 (the scheme is of
  second order in space; ROS2 in time), so one refinement halves the cell size.
"""

from __future__ import annotations

import numpy as np

import reduced
import thinfilm
from reduced.contract import check_range

#: substrate bins of the reduced model's deposit: F(r) is exact at their edges (multiples of 1e-3 R0)
DEPOSIT_BINS = 1000


def reduced_model(scene, resolution: float = 1.0):
    """The reduced model (`reduced.simulate`) with its exact deposit on `DEPOSIT_BINS` bins."""
    resolution = check_range("resolution", resolution, 1e-2, 1e2)
    rtol = min(max(1e-10 / resolution**8, 1e-15), 1e-2)
    ds = reduced.simulate(scene, rtol=rtol, atol=min(rtol * 1e-2, 1e-12))
    edges = np.linspace(0.0, 1.0, DEPOSIT_BINS + 1)
    mu = reduced.deposit_profile(ds, edges)
    deposit = {"units": "1/R0^2", "long_name": "deposit density, annulus mean (exact: Eq. 12)"}
    return ds.assign(
        deposit=("bin", mu.values, deposit),
        r_deposit=("bin", 0.5 * (edges[1:] + edges[:-1]), {"units": "R0", "long_name": "bin centre"}),
    )


reduced_model.model_class = "cap"


def thinfilm_model(scene, resolution: float = 1.0):
    """The thin film (`thinfilm.simulate`) on 100 x resolution cells, rtol 1e-5 / resolution^2."""
    resolution = check_range("resolution", resolution, 0.16, 64.0)
    return thinfilm.simulate(scene, n_cells=int(round(100 * resolution)), rtol=1e-5 / resolution**2, progress=False)


thinfilm_model.model_class = "film"

#: the models `multiring verify --model` knows by name
NAMED_MODELS = {
    "reduced": "comparisons.verify.models:reduced_model",
    "thinfilm": "comparisons.verify.models:thinfilm_model",
    "scipy": "comparisons.verify.examples.scipy_model:simulate",
    "shifted-ring": "comparisons.verify.examples.shifted_ring:simulate",
}
