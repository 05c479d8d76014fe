"""The compiled kernel's building blocks."""

import numpy as np
from scipy.integrate import DOP853

from reduced import _core, _dop853


def test_dop853_table_is_scipys():
    for name in ("A", "B", "C", "E3", "E5"):
        np.testing.assert_array_equal(getattr(_dop853, name), getattr(DOP853, name))


def test_quintic_hermite_reproduces_a_quintic():
    # the interpolant is exact for polynomials of degree 5
    coeff = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 0.25])
    poly = np.polynomial.Polynomial(coeff)
    d1, d2 = poly.deriv(1), poly.deriv(2)
    a, b = 0.2, 1.7
    h = b - a
    for u in np.linspace(0, 1, 7):
        value, slope = _core._hermite5(u, h, poly(a), d1(a), d2(a), poly(b), d1(b), d2(b))
        assert abs(value - poly(a + u * h)) < 1e-13
        assert abs(slope / h - d1(a + u * h)) < 1e-12
