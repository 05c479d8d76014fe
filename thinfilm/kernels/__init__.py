"""The film's compiled kernels: right-hand side and Jacobian, linear algebra, step checks.

Callers use the names below and the layout constants; the underscore modules are this
package's own (`thinfilm.kernels._film` holds `evaluate` and its inlined steps).
"""

from ._film import evaluate
from ._layout import BAND_ROWS, KL, KU
from ._linalg import bordered_solve, factor, factor_bordered, solve
from ._steps import admissible, deposited_share, error_norm, lay_in_place, lay_step, thickest_face

__all__ = [
    "BAND_ROWS",
    "KL",
    "KU",
    "admissible",
    "bordered_solve",
    "deposited_share",
    "error_norm",
    "evaluate",
    "factor",
    "factor_bordered",
    "lay_in_place",
    "lay_step",
    "solve",
    "thickest_face",
]
