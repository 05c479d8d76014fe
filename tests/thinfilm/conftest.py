"""Fixtures of the thin-film tests: stricter floating-point errors, one shared pinned run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm


@pytest.fixture(autouse=True)
def _raise_on_float_errors():
    """Stricter than the project's fixture: underflow raises too (the film kernels never underflow)."""
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


@pytest.fixture(scope="session")
def pinned_run():
    """The pinned drop (alpha = inf, theta_R = 0, k_ev = 1e-3) to V = 0.05 at n_cells = 64, angle "volume"."""
    scene = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)
    return thinfilm.simulate(scene, volume_end=0.05, n_cells=64, rtol=1e-5, atol=1e-9, progress=False, angle="volume")
