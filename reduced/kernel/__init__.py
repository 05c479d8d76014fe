"""The compiled kernel of the reduced model, behind a small public surface.

One run: fill the parameter vector of a scene (`parameters`, or `fill_parameters` from
compiled code) and the numerics vector (`numerics_vector`), `integrate` them, and read the
result by name (`KernelRun`); `check_invariants` marks a run that breaks the model's
invariants. The compiled sweep calls exactly these compiled functions for every point.

The layouts of the vectors and of the sample table are named (``P_*``, ``Q_*``, ``I_*``,
``COL_*``) for compiled callers; Python callers use `KernelRun`. The vector field and the
stick-slip rules (`rhs`, `switching`, `initial_state`, `watched_direction`,
`pinned_stick_phase`, `accumulation`) are public so that another integrator (the compiled
peer of the benchmarks) runs the same equations and the same state machine. The deposit's
inversion (`fractions`, `annulus_means`, `fraction_inside`) reads the sample table too.

Modules, lowest first: `_layout` (codes, layouts, the compiler options), `_model` (the
vector field, Eq. 9 in ln V and ln R, and the switching functions of Eq. 10), `_dop853`
and `_stepper` (the DOP853 and Rodas4 steps), `_events` (locating a switch),
`_machine` (the state machine, `integrate`), `_inputs`, `_result`, `_inversion`.
"""

from ._events import FALLING, RISING, UNWATCHED, watched_direction
from ._inputs import fill_parameters, friction_inputs, numerics_vector, parameters
from ._inversion import annulus_means, fraction_inside, fractions, hermite5, log_radii
from ._layout import (
    ANGLE,
    COL_D2RHO,
    COL_DRHO,
    COL_RHO,
    COL_SIGMA,
    COL_STATE,
    COL_TIME,
    CONSTANT,
    I_EVENTS,
    I_OUTCOME,
    I_R_ACC,
    I_REJECTED,
    I_RHS_EVALS,
    I_STEPS,
    I_T_ACC,
    N_COLS,
    N_INFO,
    N_NUMERICS,
    N_PARAMS,
    N_SWITCHING,
    P_B,
    P_LOG_THETA0,
    P_LOG_THETAR,
    P_SWITCHES,
    P_THETA0,
    P_THETAE2,
    P_W_CONSTANT,
    P_W_SLIP,
    P_W_STICK,
    P_WEIGHTS,
    Q_ACC_RTOL,
    Q_ATOL,
    Q_MAX_EVENTS,
    Q_MAX_STEP,
    Q_MAX_STEPS,
    Q_RTOL,
    Q_SIGMA_END,
    SLIP,
    SLIP_RATE,
    STICK,
    STICK_RATE,
    kernel_jit,
    kernel_jit_inline,
)
from ._machine import accumulation, initial_state, integrate, pinned_stick_phase
from ._model import angle_margin, friction_weight, rhs, second_derivative, switching
from ._result import KernelRun, check_invariants, invariant_error, message_of, outcome_message, outcome_of, ring_values

#: the kernel's source files: a compiled function that calls the kernel contains its code,
#: and numba's cache of it is keyed on its own file only (see `_layout`)
SOURCES = (
    "_dop853.py",
    "_events.py",
    "_inputs.py",
    "_layout.py",
    "_machine.py",
    "_model.py",
    "_result.py",
    "_stepper.py",
)

__all__ = [
    "ANGLE",
    "COL_D2RHO",
    "COL_DRHO",
    "COL_RHO",
    "COL_SIGMA",
    "COL_STATE",
    "COL_TIME",
    "CONSTANT",
    "FALLING",
    "I_EVENTS",
    "I_OUTCOME",
    "I_REJECTED",
    "I_RHS_EVALS",
    "I_R_ACC",
    "I_STEPS",
    "I_T_ACC",
    "N_COLS",
    "N_INFO",
    "N_NUMERICS",
    "N_PARAMS",
    "N_SWITCHING",
    "P_B",
    "P_LOG_THETA0",
    "P_LOG_THETAR",
    "P_SWITCHES",
    "P_THETA0",
    "P_THETAE2",
    "P_WEIGHTS",
    "P_W_CONSTANT",
    "P_W_SLIP",
    "P_W_STICK",
    "Q_ACC_RTOL",
    "Q_ATOL",
    "Q_MAX_EVENTS",
    "Q_MAX_STEP",
    "Q_MAX_STEPS",
    "Q_RTOL",
    "Q_SIGMA_END",
    "RISING",
    "SLIP",
    "SLIP_RATE",
    "SOURCES",
    "STICK",
    "STICK_RATE",
    "UNWATCHED",
    "watched_direction",
    "KernelRun",
    "accumulation",
    "angle_margin",
    "annulus_means",
    "check_invariants",
    "fill_parameters",
    "fraction_inside",
    "fractions",
    "friction_inputs",
    "friction_weight",
    "hermite5",
    "initial_state",
    "integrate",
    "invariant_error",
    "kernel_jit",
    "kernel_jit_inline",
    "log_radii",
    "message_of",
    "numerics_vector",
    "outcome_message",
    "outcome_of",
    "parameters",
    "pinned_stick_phase",
    "rhs",
    "ring_values",
    "second_derivative",
    "switching",
]
