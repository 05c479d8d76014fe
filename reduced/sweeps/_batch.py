"""A batch of sweep points run and summarised in compiled code: the per-point path without Python.

`run_points` does for every point of a batch what `reduced.run_summary` and the theory
functions do for one scene, by calling the same compiled functions: it fills the kernel's
parameter vector (`reduced.kernel.fill_parameters`), runs `reduced.kernel.integrate`,
checks the invariants (`reduced.kernel.check_invariants`), finds the stick phases
(`reduced.contract.rings.stick_phase_bounds`) and evaluates Eqs. 16, 17, 20 and 21
(`reduced.theory`'s ``*_of`` functions). `summarise_rings` applies the visible-ring rule
(`reduced.contract.rings.visible_flags`) and R_S (`innermost_radius`); the radii and solute
come from `reduced.kernel.ring_values` between the two compiled steps, as in `run_summary`.
One definition of each rule is what makes a batched sweep identical to a per-point one, and
`tests/reduced/test_sweep.py` checks it.

numba caches a compiled function keyed on its own file only, and these functions contain
the kernel compiled into them: `_drop_stale_cache` removes their cache when a source file
of the kernel, the theory or the ring rules changes, so that they never run an older
kernel than `integrate` itself.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
from pathlib import Path

import numpy as np

from .. import kernel
from ..contract import MIN_SOLUTE, RESOLUTION
from ..contract.friction import friction_law
from ..contract.rings import innermost_radius, stick_phase_bounds, visible_flags
from ..kernel import (
    COL_RHO,
    COL_SIGMA,
    COL_STATE,
    COL_TIME,
    I_AVG_CAUSE,
    I_EVENTS,
    I_OUTCOME,
    I_R_ACC,
    I_R_AVG,
    I_RETRIES,
    I_RTOL_USED,
    I_STEPS,
    I_T_ACC,
    I_T_AVG,
    kernel_jit,
)
from ..numerics import Numerics
from ..theory import (
    alpha_pinning_threshold_of,
    critical_k_ev_of,
    innermost_ring_radius_of,
    line_creeps_of,
    multiring_possible_of,
)

#: columns of the per-point float output of `run_points`
(
    F_DRYING_TIME,
    F_END_SIGMA,
    F_END_RHO,
    F_R_ACC,
    F_T_ACC,
    F_STEPS,
    F_EVENTS,
    F_RS_THEORY,
    F_CRITICAL_K_EV,
    F_ALPHA_THRESHOLD,
    F_R_AVG,
    F_T_AVG,
    F_AVG_CAUSE,
    F_RTOL_USED,
    F_RETRIES,
) = range(15)
N_FLOATS = 15
#: columns of the per-point integer output of `run_points`
K_OUTCOME, K_STICK_PHASES, K_MULTIRING, K_CREEPS = range(4)
N_INTS = 4
#: columns of the per-point friction input of `run_points` (`reduced.kernel.friction_inputs`)
N_FRICTION = 4

#: files whose functions or constants are compiled into this module's functions
_SOURCES = (
    *(f"kernel/{name}" for name in kernel.SOURCES),
    "theory.py", "contract/scene.py", "contract/rings.py", "contract/schema.py", "contract/outcome.py",
)  # fmt: skip


def _drop_stale_cache() -> None:
    """Remove this module's numba cache if a source compiled into it changed since it was written."""
    here = Path(__file__)
    cache = here.parent / "__pycache__"
    digest = hashlib.sha256()
    for name in _SOURCES:
        digest.update((here.parents[1] / name).read_bytes())
    stamp = cache / f"{here.stem}.kernel-sources"
    with contextlib.suppress(OSError):  # a read-only tree keeps whatever cache it has
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for path in cache.glob(f"{here.stem}.*.nb[ic]"):
            path.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())


_drop_stale_cache()


@kernel_jit
def _theory(floats, ints, i, theta_0, theta_e, theta_r, k_ev, C, stick_friction):
    """Eqs. 16, 17, 20 and 21 and the creep test of point i, into its output rows."""
    threshold = alpha_pinning_threshold_of(theta_0, theta_e, theta_r, k_ev, C)
    floats[i, F_RS_THEORY] = innermost_ring_radius_of(theta_0, theta_e, theta_r, k_ev, C)
    floats[i, F_CRITICAL_K_EV] = critical_k_ev_of(theta_0, theta_e, theta_r, C)
    floats[i, F_ALPHA_THRESHOLD] = threshold
    ints[i, K_MULTIRING] = 1 if multiring_possible_of(theta_0, theta_e, theta_r, k_ev, C) else 0
    ints[i, K_CREEPS] = 1 if line_creeps_of(stick_friction, threshold) else 0


@kernel_jit
def _run_summary(floats, ints, i, table, info):
    """The end of point i's run and its outcome, into its output rows."""
    rows = table.shape[0]
    floats[i, F_DRYING_TIME] = table[rows - 1, COL_TIME]
    floats[i, F_END_SIGMA] = table[rows - 1, COL_SIGMA]
    floats[i, F_END_RHO] = table[rows - 1, COL_RHO]
    floats[i, F_R_ACC] = info[I_R_ACC]
    floats[i, F_T_ACC] = info[I_T_ACC]
    floats[i, F_STEPS] = info[I_STEPS]
    floats[i, F_EVENTS] = info[I_EVENTS]
    floats[i, F_R_AVG] = info[I_R_AVG]
    floats[i, F_T_AVG] = info[I_T_AVG]
    floats[i, F_AVG_CAUSE] = info[I_AVG_CAUSE]
    floats[i, F_RTOL_USED] = info[I_RTOL_USED]
    floats[i, F_RETRIES] = info[I_RETRIES]
    ints[i, K_OUTCOME] = int(info[I_OUTCOME])


@kernel_jit
def run_points(theta_0, theta_e, theta_r, k_ev, C, friction, stick_friction, q):
    """Run and summarise a batch of scenes (one entry of each field array per point).

    ``friction`` holds per point the friction law's kernel inputs (`N_FRICTION` columns:
    `reduced.kernel.friction_inputs`), ``stick_friction`` its stick state's k_cl (NaN
    without one: `reduced.theory.stick_friction`); ``q`` is the numerics vector and
    ``rtol`` the tolerance of the invariant check. Returns the float and integer columns
    per point (``F_*``, ``K_*``), the offsets of each point's stick phases in the flat
    arrays and, per stick phase, ln R and sigma = -ln V where it began and where it ended.
    """
    n = theta_0.size
    floats = np.empty((n, N_FLOATS))
    ints = np.empty((n, N_INTS), dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    ends = np.empty((4, 16 * n + 16))  # ln R and sigma at the two ends of every stick phase
    p = np.empty(kernel.N_PARAMS)
    count = 0
    for i in range(n):
        w = friction[i]
        kernel.fill_parameters(p, theta_0[i], theta_e[i], theta_r[i], k_ev[i], C[i], w[0], w[1], w[2], w[3])
        table, info = kernel.integrate_checked(p, q, math.log(theta_0[i]), math.log(theta_e[i]))
        first, last = stick_phase_bounds(table[:, COL_STATE])
        if count + first.size > ends.shape[1]:
            bigger = np.empty((4, max(count + first.size, 2 * ends.shape[1])))
            bigger[:, :count] = ends[:, :count]
            ends = bigger
        for k in range(first.size):
            ends[0, count + k] = table[first[k], COL_RHO]
            ends[1, count + k] = table[last[k], COL_RHO]
            ends[2, count + k] = table[first[k], COL_SIGMA]
            ends[3, count + k] = table[last[k], COL_SIGMA]
        count += first.size
        offsets[i + 1] = count
        _run_summary(floats, ints, i, table, info)
        ints[i, K_STICK_PHASES] = first.size
        _theory(floats, ints, i, theta_0[i], theta_e[i], theta_r[i], k_ev[i], C[i], stick_friction[i])
    return floats, ints, offsets, ends[0, :count], ends[1, :count], ends[2, :count], ends[3, :count]


@kernel_jit
def summarise_rings(radius_pin, radius_depin, solute, offsets, r_acc, min_solute, resolution):
    """Visible rings, their count and R_S per point.

    The flat arrays hold every point's stick phases, outermost first, point i's from
    ``offsets[i]`` to ``offsets[i + 1]``. Returns the visible-ring counts, R_S per point and
    whether each stick phase is visible (1.0 or 0.0, flat like the inputs).
    """
    n = offsets.size - 1
    ring_count = np.zeros(n, dtype=np.int64)
    innermost = np.full(n, math.nan)
    visibles = np.zeros(radius_pin.size)
    for i in range(n):
        a = offsets[i]
        b = offsets[i + 1]
        pins = radius_pin[a:b]
        flags, visible_count, inner = visible_flags(pins, radius_depin[a:b], solute[a:b], min_solute, resolution)
        ring_count[i] = visible_count
        innermost[i] = innermost_radius(pins, inner, r_acc[i], resolution)
        for k in range(b - a):
            visibles[a + k] = flags[k]
    return ring_count, innermost, visibles


def friction_columns(friction: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The `run_points` friction inputs and stick friction of every point, from its law's name and alpha.

    Each distinct (law, alpha) is asked once: a sweep's points share few of them.
    """
    asked = {}
    columns = np.empty((alpha.size, N_FRICTION))
    stick = np.empty(alpha.size)
    for i, key in enumerate(zip(friction.tolist(), alpha.tolist())):
        if key not in asked:
            law = friction_law(key[0])
            asked[key] = (kernel.friction_inputs(law, key[1]), law.stick_friction(key[1]))
        columns[i], stick[i] = asked[key]
    return columns, stick


def warm_up() -> None:
    """Compile (or load from the cache) the functions of this module, e.g. before forking workers."""
    one = np.array([0.4])
    friction, stick = friction_columns(np.array(["two-state"]), np.array([100.0]))
    q = kernel.numerics_vector(Numerics())
    floats, ints, offsets, *ends = run_points(
        one, one, one * 0.5, np.array([0.1]), np.array([10.0]), friction, stick, q
    )
    radius_pin, radius_depin, solute = kernel.ring_values(*ends)
    summarise_rings(radius_pin, radius_depin, solute, offsets, floats[:, F_R_ACC], MIN_SOLUTE, RESOLUTION)


def outcome_messages(outcome, floats) -> list[str]:
    """`reduced.kernel.outcome_message` of every point of a batch, with its `reduced.kernel.averaging_message`."""
    columns = (F_DRYING_TIME, F_END_SIGMA, F_END_RHO, F_R_ACC, F_T_ACC, F_STEPS, F_EVENTS)
    averaged = (F_R_AVG, F_T_AVG, F_AVG_CAUSE)
    retried = (F_RTOL_USED, F_RETRIES)
    return [
        kernel.outcome_message(code, *values) + kernel.averaging_message(*where) + kernel.retry_message(*retry)
        for code, values, where, retry in zip(
            outcome.tolist(),
            zip(*(floats[:, c].tolist() for c in columns)),
            zip(*(floats[:, c].tolist() for c in averaged)),
            zip(*(floats[:, c].tolist() for c in retried)),
        )
    ]
