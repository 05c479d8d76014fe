"""The compiled kernel's conventions: the layout of what it reads and writes, its codes, its compiler.

`reduced.kernel.fill_parameters` fills the parameter vector ``p`` and
`reduced.kernel.numerics_vector` the numerics vector ``q``; `reduced.kernel.integrate`
returns the sample table (one row per sample, columns ``COL_*``) and the info vector
(entries ``I_*``), which `reduced.kernel.KernelRun` reads by name. The vectors are plain
float64 arrays so that one compiled signature serves every scene and every friction law.

Every compiled function of the kernel is decorated with `kernel_jit` (or
`kernel_jit_inline`). Know one limitation of its cache when editing the kernel: numba
invalidates a cached function only when the file that defines it changes, not when a
function it calls (or a constant it reads) in another file does. After editing one kernel
module, the functions of the others that call it may load stale machine code from
``reduced/kernel/__pycache__`` (``*.nbi``, ``*.nbc``): delete those files, or run with
``NUMBA_CACHE_DIR`` set to an empty directory. ``tests/reduced/test_kernel.py`` compares
the compiled kernel with its source run as plain Python, which catches a stale cache that
computes differently.
"""

from __future__ import annotations

import numba

from ..contract.outcome import Outcome
from ..contract.schema import STATE_CONSTANT, STATE_SLIP, STATE_STICK

# error_model="numpy": a trial step that overshoots gives inf or NaN (and is rejected by the
# step-size control) instead of raising ZeroDivisionError inside the kernel.
_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}
kernel_jit = numba.njit(**_OPTIONS)
# For the routines `integrate` calls once per step: numba inlines them into the caller's IR.
# LLVM keeps them as calls (they are large and take several arrays), and a call costs about
# 25 ns a step, 5 % of a run.
kernel_jit_inline = numba.njit(inline="always", **_OPTIONS)

# contact-line states, as recorded in COL_STATE
SLIP, STICK, CONSTANT = STATE_SLIP, STATE_STICK, STATE_CONSTANT

# switching functions (see `_model.switching`): the angle falls to theta_R, the stick rate
# d theta/dt turns positive, the slip rate d theta/dt reaches zero
ANGLE, STICK_RATE, SLIP_RATE = 0, 1, 2
N_SWITCHING = 3

# outcome codes, as plain integers for the compiled code (`Outcome` is the vocabulary)
COMPLETED = int(Outcome.COMPLETED)
ACCUMULATED = int(Outcome.ACCUMULATED)
MAX_STEPS = int(Outcome.MAX_STEPS)
MAX_EVENTS = int(Outcome.MAX_EVENTS)
STEP_TOO_SMALL = int(Outcome.STEP_TOO_SMALL)
NON_FINITE = int(Outcome.NON_FINITE)
INVARIANT_BROKEN = int(Outcome.INVARIANT_BROKEN)

# layout of the parameter vector: the scene's terms, then the friction law's weight
# w = 1 / (1 + k_cl) of each state (`P_WEIGHTS + state`), whether the line switches, and
# the relaxation rate of a line that moves freely (`_inputs.free_line_rate`), then the two below
P_THETA0, P_THETAE2, P_LOG_THETA0, P_LOG_THETAR, P_B, P_WEIGHTS = range(6)
P_W_SLIP, P_W_STICK, P_W_CONSTANT = P_WEIGHTS + SLIP, P_WEIGHTS + STICK, P_WEIGHTS + CONSTANT
P_SWITCHES = P_WEIGHTS + 3
P_FREE_RATE = P_WEIGHTS + 4
# ln(theta_0 / theta_e), and 1.0 where the state variable is the angle's distance to
# theta_e, z = ln(theta_e / theta), instead of rho = ln R (`_model.state_rho`): the
# kernel sets it in the copy of ``p`` its slip phases use
P_LOG_ANGLE_RATIO = P_WEIGHTS + 5
P_ANGULAR = P_WEIGHTS + 6
N_PARAMS = P_ANGULAR + 1
# layout of the numerics vector
(Q_RTOL, Q_ATOL, Q_MAX_STEP, Q_SIGMA_END, Q_ACC_RTOL, Q_MAX_STEPS, Q_MAX_EVENTS, Q_CYCLE_RESOLUTION) = range(8)
N_NUMERICS = 8
# layout of the info vector returned with the samples
I_OUTCOME, I_STEPS, I_EVENTS, I_REJECTED, I_R_ACC, I_T_ACC, I_RHS_EVALS, I_METHOD, I_STIFF_STEPS = range(9)
# where the stick-slip cycles, finer than ``q[Q_CYCLE_RESOLUTION]`` R (Eq. 15), began to be
# averaged (`_machine.held_phase`): R and t, NaN if they were not
I_R_AVG, I_T_AVG = 9, 10
# depinnings by the stick rate refused in stiff stick steps, where the quasi-static line's
# angle still fell (`_events.first_switch`)
I_REFUSED = 11
# why the cycles were averaged (`_machine.integrate`): AVERAGED_FINE, finer than the cycle
# resolution; AVERAGED_AT_EVENT_LIMIT, the run was about to reach ``q[Q_MAX_EVENTS]``
I_AVG_CAUSE = 12
# the rtol the run's result was integrated with, and how many times it was tightened
# (`_result.integrate_checked`): ``q[Q_RTOL]`` and 0, unless the invariants broke at that
I_RTOL_USED, I_RETRIES = 13, 14
N_INFO = 15
AVERAGED_FINE, AVERAGED_AT_EVENT_LIMIT = 0, 1

# the integration methods of a run, as ``info[I_METHOD]`` records them (`_machine`): Rodas4
# where a stick phase is stiff, else DOP853; or, for a scene whose freely moving line is
# stiff (`_inputs.free_line_rate` above `STIFF_SCENE_RATE`), Rodas4 where a phase of any state is
RODAS4_IN_STICK, RODAS4_IN_EVERY_STATE = 0, 1
# measured on a constant-friction line at theta_0 = theta_e = 0.4, rtol 1e-10, against the
# default scene's time: rate 680 (k_ev = 1e-4) 1.96x with DOP853 outside stick, 2.03x with
# Rodas4 allowed; rate 2270 (k_ev = 3e-5) 6.7x and 2.9x; rate 6800 (1e-5) 13.6x and 2.8x
STIFF_SCENE_RATE = 1e3


# columns of the sample table
COL_SIGMA, COL_RHO, COL_TIME, COL_STATE, COL_DRHO, COL_D2RHO = range(6)
N_COLS = 6
