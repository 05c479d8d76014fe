"""Shared test settings: floating-point errors raise, figures go to a file backend."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _raise_on_floating_point_errors():
    """Overflow, invalid operations and division by zero fail the test (as in py-pde)."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)
