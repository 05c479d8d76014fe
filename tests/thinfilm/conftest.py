"""Fixtures of the thin-film tests: floating-point errors raise, one shared pinned run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm


@pytest.fixture(autouse=True)
def _raise_on_float_errors():
    """As the project's fixture: overflow, invalid operations and division by zero raise.

    Underflow does not raise: the solute a dry cell holds is laid down at a fast rate, and
    what is left of it decays through the subnormal numbers to zero, which is the right
    value."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


@pytest.fixture(scope="session")
def pinned_run():
    """The pinned drop (alpha = inf, theta_R = 0, k_ev = 1e-3) to V = 0.05 at n_cells = 64, angle "volume"."""
    scene = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)
    return thinfilm.simulate(scene, volume_end=0.05, n_cells=64, rtol=1e-5, atol=1e-9, progress=False, angle="volume")
