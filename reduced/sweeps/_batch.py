"""A batch of sweep points run and summarised in compiled code: the per-point path without Python.

`run_points` does for every point of a batch what `reduced.run_summary` and the theory
functions do for one scene: it fills the kernel's parameter vector (as
`reduced.simulate.kernel_inputs`), runs `reduced._kernel.integrate`, applies the invariant
check of `reduced.simulate.run_kernel`, finds the stick phases, and evaluates Eqs. 16, 17,
20 and 21 (`reduced.theory`). `summarise_rings` picks the visible rings
(`reduced.contract.rings.visible_rings`) and R_S (`innermost_ring`). Both give the same
bits as the Python path; that is what makes a batched sweep identical to a per-point one,
and `tests/reduced/test_sweep.py` checks it. Three things keep it so:

- Python evaluates ``x**2`` of a float as the C library's ``pow(x, 2.0)``, which is not
  always the correctly rounded ``x * x`` (about 1 in 1000 arguments differ in the last
  bit). LLVM rewrites a ``pow`` with the constant exponent 2.0 into ``x * x``, so the
  exponents reach the compiled code as an array (`POWERS`), not as constants; where the
  Python path squares a NumPy array (``theta**2`` in `reduced.theory.g`), so does this code.
- NumPy's vectorised ``exp`` is not the C library's (it differs in the last bit for some
  arguments on AVX-512 machines), and `run_summary` takes the ring radii and the deposited
  solute with NumPy: the compiled code returns the logarithmic values and the caller
  exponentiates them with NumPy (`ring_values`), between the two compiled steps.
- ``math.log``, ``math.expm1`` and ``pow`` compile to the same C library calls that Python makes.

numba caches a compiled function keyed on its own file only, and these functions contain
the kernel compiled into them: `_drop_stale_cache` removes their cache when a kernel
source file changes, so that they never run an older kernel than `integrate` itself.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
from pathlib import Path

import numpy as np

from .._kernel import integrate
from .._layout import (
    ACCUMULATED,
    COL_RHO,
    COL_SIGMA,
    COL_STATE,
    COL_TIME,
    COMPLETED,
    I_EVENTS,
    I_OUTCOME,
    I_R_ACC,
    I_STEPS,
    I_T_ACC,
    N_PARAMS,
    P_ALPHA_INF,
    P_B,
    P_FRICTION,
    P_LOG_THETA0,
    P_LOG_THETAR,
    P_THETA0,
    P_THETAE2,
    P_W_STICK,
    STICK,
    kernel_jit,
)
from ..contract import Outcome, Scene
from ..numerics import Numerics
from ..simulate import kernel_inputs
from ..theory import CREEP_FACTOR

#: exponents of the scene's and the theory's powers, in this order: 2, 3, 1/3, 2/3
POWERS = np.array([2.0, 3.0, 1.0 / 3.0, 2.0 / 3.0])
_SQRT_2PI = math.sqrt(2 * math.pi)  # as `reduced.theory.critical_k_ev_of` writes it
_SQRT_2 = math.sqrt(2.0)  # `Scene.theta_c`
_INVARIANT_BROKEN = int(Outcome.INVARIANT_BROKEN)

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
) = range(10)
N_FLOATS = 10
#: columns of the per-point integer output of `run_points`
K_OUTCOME, K_STICK_PHASES, K_MULTIRING, K_CREEPS = range(4)
N_INTS = 4

#: files of `reduced` whose functions or constants are compiled into this module's functions
_KERNEL_SOURCES = (
    "_kernel.py", "_events.py", "_stepper.py", "_model.py", "_dop853.py", "_layout.py", "theory.py",
    "contract/schema.py", "contract/outcome.py",
)  # fmt: skip


def _drop_stale_cache() -> None:
    """Remove this module's numba cache if a kernel source changed since it was written."""
    here = Path(__file__)
    cache = here.parent / "__pycache__"
    digest = hashlib.sha256()
    for name in _KERNEL_SOURCES:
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
def _python_max3(a, b, c):
    """``max(a, b, c)`` as Python computes it (the first of equals; NaN only where Python keeps it)."""
    m = a
    if b > m:
        m = b
    if c > m:
        m = c
    return m


@kernel_jit
def _invariant_error(table, n, log_theta_0, log_theta_e, powers):
    """`reduced.simulate.invariant_error` of the first n rows of a sample table."""
    rise = 0.0
    for j in range(1, n):
        d = table[j, COL_RHO] - table[j - 1, COL_RHO]
        if math.isnan(d) or math.isnan(rise):
            rise = math.nan
        elif d > rise:
            rise = d
    top = -math.inf
    for j in range(n):
        value = log_theta_0 - table[j, COL_SIGMA] - 3.0 * table[j, COL_RHO]
        if math.isnan(value) or math.isnan(top):
            top = math.nan
        elif value > top:
            top = value
    above = math.expm1(top - log_theta_e)
    return _python_max3(rise, above - 1e-12, 0.0)


@kernel_jit
def _g(prefactor, theta, theta_e, powers):
    """`reduced.theory.g` at one angle (theta squared as NumPy squares it: theta * theta)."""
    return prefactor / (theta * theta * (theta_e ** powers[0] - theta * theta))


@kernel_jit
def _grow(values, size):
    """`values` with room for at least `size` entries (doubled), its first entries kept."""
    if size <= values.size:
        return values
    bigger = np.empty(max(size, 2 * values.size))
    bigger[: values.size] = values
    return bigger


@kernel_jit
def run_points(theta_0, theta_e, theta_r, k_ev, C, alpha, two_state, q, rtol, powers):
    """Run and summarise a batch of scenes (one entry of each field array per point).

    ``two_state`` is 1 where the friction rule is "two-state"; ``q`` is the numerics vector
    of `reduced.simulate.kernel_inputs`, ``rtol`` the tolerance of the invariant check and
    ``powers`` is `POWERS`. Returns the float and integer columns per point (``F_*``,
    ``K_*``), the offsets of each point's stick phases in the flat arrays and, per stick
    phase, ln R and sigma = -ln V where it began and where it ended.
    """
    n = theta_0.size
    floats = np.empty((n, N_FLOATS))
    ints = np.empty((n, N_INTS), dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    rho_first = np.empty(16 * n + 16)
    rho_last = np.empty(16 * n + 16)
    sigma_first = np.empty(16 * n + 16)
    sigma_last = np.empty(16 * n + 16)
    p = np.empty(N_PARAMS)
    count = 0
    for i in range(n):
        th0 = theta_0[i]
        te = theta_e[i]
        tr = theta_r[i]
        kev = k_ev[i]
        c = C[i]
        al = alpha[i]
        te3 = te ** powers[1]
        volume_factor = math.pi * th0 / 4.0
        # kernel_inputs
        p[P_THETA0] = th0
        p[P_THETAE2] = te ** powers[0]
        p[P_LOG_THETA0] = math.log(th0)
        p[P_LOG_THETAR] = math.log(tr) if tr > 0 else -math.inf
        capillary_speed = volume_factor ** powers[2] / (6.0 * c * te3 * kev)
        p[P_B] = capillary_speed / th0
        p[P_W_STICK] = 0.0 if math.isinf(al) else 1.0 / (1.0 + al)
        p[P_ALPHA_INF] = 1.0 if math.isinf(al) else 0.0
        p[P_FRICTION] = 0.0 if two_state[i] != 0 and al > 0.0 else 1.0
        table, info = integrate(p, q)
        rows = table.shape[0]
        outcome = int(info[I_OUTCOME])
        if outcome == COMPLETED or outcome == ACCUMULATED:
            if _invariant_error(table, rows, p[P_LOG_THETA0], math.log(te), powers) > 10.0 * rtol:
                outcome = _INVARIANT_BROKEN
        # stick phases: runs of stick samples (reduced.contract.stick_phases)
        start = -1
        for j in range(rows + 1):
            stick = j < rows and table[j, COL_STATE] == STICK
            if stick and start < 0:
                start = j
            elif not stick and start >= 0:
                rho_first = _grow(rho_first, count + 1)
                rho_last = _grow(rho_last, count + 1)
                sigma_first = _grow(sigma_first, count + 1)
                sigma_last = _grow(sigma_last, count + 1)
                rho_first[count] = table[start, COL_RHO]
                rho_last[count] = table[j - 1, COL_RHO]
                sigma_first[count] = table[start, COL_SIGMA]
                sigma_last[count] = table[j - 1, COL_SIGMA]
                count += 1
                start = -1
        offsets[i + 1] = count
        floats[i, F_DRYING_TIME] = table[rows - 1, COL_TIME]
        floats[i, F_END_SIGMA] = table[rows - 1, COL_SIGMA]
        floats[i, F_END_RHO] = table[rows - 1, COL_RHO]
        floats[i, F_R_ACC] = info[I_R_ACC]
        floats[i, F_T_ACC] = info[I_T_ACC]
        floats[i, F_STEPS] = info[I_STEPS]
        floats[i, F_EVENTS] = info[I_EVENTS]
        ints[i, K_OUTCOME] = outcome
        ints[i, K_STICK_PHASES] = offsets[i + 1] - offsets[i]
        # reduced.theory: Eq. 17, Eqs. 20 and 21, Eq. 16 and the creep test
        te2 = te ** powers[0]
        tr2 = tr ** powers[0]
        critical = tr2 * (te2 - tr2) / (c * (th0 / _SQRT_2PI) ** powers[3] * te3)
        multiring = 0.0 < tr < te and kev <= critical
        prefactor = 2.0 * c * te3 * volume_factor ** powers[3] * kev / math.pi
        theta_c = te / _SQRT_2
        if not multiring:
            r_s = math.nan
        elif tr > theta_c:
            r_s = _g(prefactor, tr, te, powers)
        else:
            r_s = 8.0 * c * volume_factor ** powers[3] * kev / (math.pi * te)
        worst = theta_c if tr < theta_c else tr
        threshold = (1.0 / _g(prefactor, worst, te, powers) - 1.0) / 4.0
        threshold = threshold if threshold > 0.0 else 0.0  # max(0.0, threshold)
        creeps = two_state[i] != 0 and not math.isinf(al) and al < CREEP_FACTOR * threshold
        floats[i, F_RS_THEORY] = r_s
        floats[i, F_CRITICAL_K_EV] = critical
        floats[i, F_ALPHA_THRESHOLD] = threshold
        ints[i, K_MULTIRING] = 1 if multiring else 0
        ints[i, K_CREEPS] = 1 if creeps else 0
    return floats, ints, offsets, rho_first[:count], rho_last[:count], sigma_first[:count], sigma_last[:count]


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
        last = math.inf
        last_visible = -1
        for k in range(a, b):
            # the next stick phase inwards that the resolution separates from this one, or the centre
            inner = 0.0
            for m in range(k + 1, b):
                if radius_pin[m] <= radius_pin[k] - resolution:
                    inner = radius_pin[m]
                    break
            band = radius_pin[k] - radius_depin[k]
            stands_out = band <= 0.5 * (radius_pin[k] - inner)
            if solute[k] >= min_solute and stands_out and last - radius_pin[k] >= resolution:
                last = radius_pin[k]
                last_visible = k
                ring_count[i] += 1
                visibles[k] = 1.0
        if last_visible >= 0 and not math.isnan(r_acc[i]):
            innermost[i] = r_acc[i]
        elif last_visible >= 0:  # `merged_inner`: the inner edge of the innermost visible ring
            ring = radius_pin[last_visible]
            inner = last_visible
            for k in range(last_visible + 1, b):
                if ring - resolution < radius_pin[k] <= ring:
                    inner = k
            innermost[i] = radius_pin[inner]
    return ring_count, innermost, visibles


def warm_up() -> None:
    """Compile (or load from the cache) the functions of this module, e.g. before forking workers."""
    one = np.array([0.4])
    q = kernel_inputs(Scene(), Numerics())[1]
    floats, ints, offsets, *logs = run_points(
        one, one, one * 0.5, np.array([0.1]), np.array([10.0]), np.array([100.0]), np.array([1]), q, 1e-10, POWERS
    )
    radius_pin, radius_depin, solute = ring_values(*logs)
    summarise_rings(radius_pin, radius_depin, solute, offsets, floats[:, F_R_ACC], 1e-5, 2e-3)


def ring_values(rho_first, rho_last, sigma_first, sigma_last):
    """Pinning and depinning radius and solute fraction of stick phases, as `run_summary` computes them."""
    radius_pin = np.exp(rho_first)
    radius_depin = np.exp(rho_last)
    solute = (1.0 - np.exp(-0.5 * sigma_last)) ** 2 - (1.0 - np.exp(-0.5 * sigma_first)) ** 2
    return radius_pin, radius_depin, solute


def outcome_messages(outcome, floats) -> list[str]:
    """`reduced.simulate.outcome_message` of every point of a batch."""
    out = []
    for code, time, sigma, rho, r_acc, t_acc, steps, events in zip(
        outcome.tolist(),
        floats[:, F_DRYING_TIME].tolist(),
        floats[:, F_END_SIGMA].tolist(),
        floats[:, F_END_RHO].tolist(),
        floats[:, F_R_ACC].tolist(),
        floats[:, F_T_ACC].tolist(),
        floats[:, F_STEPS].tolist(),
        floats[:, F_EVENTS].tolist(),
    ):
        where = f"at t={time:.6g}, V={math.exp(-sigma):.3g}, R={math.exp(rho):.6g}"
        if code == COMPLETED:
            out.append(f"completed: dried {where}")
        elif code == ACCUMULATED:
            out.append(
                f"completed: stick-slip switches accumulated at R_S={r_acc:.8g}"
                f" (t={t_acc:.6g}); the line slipped from there and dried {where}"
            )
        else:
            out.append(f"{Outcome(code).message} after {int(steps)} steps and {int(events)} switching events, {where}")
    return out
