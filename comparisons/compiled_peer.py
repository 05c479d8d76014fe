"""A compiled peer of the reduced kernel: numbalsoda's DOP853, called from numba, on the kernel's equations.

numbalsoda (https://github.com/Nicholaswogan/numbalsoda) wraps Hairer's Fortran DOP853 so
that numba functions can call it; it is the fastest ready-made way to integrate an ODE from
compiled Python. The peer integrates exactly the kernel's transformed equations (sigma =
-ln V, state (ln R, t), the vector field `reduced.kernel.rhs` compiled into a C callback)
with the kernel's stick-slip state machine (the same initial state, watched switching
functions, accumulation rule and closed-form pinned stick phase), so that a timing of the
two measures the integrator and its event handling only.

numbalsoda's `dop853` returns the solution at given points and nothing in between (each
interval between them is a fresh integration), so the switches are located by hand: a
phase is integrated in chunks whose length doubles while no watched switching function
changes sign; in the chunk where one does, trial points (the root of the chunk's quintic
Hermite interpolant, a Newton step from it, then secant steps kept inside the bracket)
are each integrated to from the bracket's lower end, which moves up whenever the trial
has not crossed, until the bracket has shrunk to rounding (as the kernel's switches).
numbalsoda's `solve_ivp` has events of its own, but locates them to an absolute 1e-8 in
sigma, ignores their direction and grows its output arrays every step, which would
cost the peer its accuracy at the 1e-9 target.

numbalsoda is in the optional ``bench`` extra (``pip install -e '.[bench]'``), which builds it
from source and needs gfortran and cmake. Without it this module still imports;
`available` says whether the peer can run and `unavailable_reason` why not.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time

import numba
import numpy as np

from reduced import Numerics, Scene, run_summary
from reduced.kernel import (
    I_RHS_EVALS,
    N_PARAMS,
    N_SWITCHING,
    P_LOG_THETAR,
    P_W_STICK,
    Q_ACC_RTOL,
    Q_ATOL,
    Q_MAX_EVENTS,
    Q_RTOL,
    Q_SIGMA_END,
    RISING,
    SLIP,
    SLIP_RATE,
    STICK,
    UNWATCHED,
    accumulation,
    angle_margin,
    friction_weight,
    hermite5,
    initial_state,
    pinned_stick_phase,
    rhs,
    second_derivative,
    switching,
    watched_direction,
)
from reduced.simulate import kernel_inputs, run_kernel

from .benchmarks import REFERENCE_NUMERICS, median_time, ring_error

# unbuffered Fortran output: its stiffness notes are then written, and silenced by
# `quiet_solver`, as they happen, instead of all at once when the process exits
os.environ.setdefault("GFORTRAN_UNBUFFERED_ALL", "1")
try:
    import numbalsoda
except ImportError as error:  # the optional `bench` extra is not installed
    numbalsoda = None
    _IMPORT_ERROR = str(error)
else:
    _IMPORT_ERROR = ""

#: the data vector the callback reads: the kernel's parameters, the friction weight, and
#: counters of right-hand-side calls and of DOP853 starts
N_DATA = N_PARAMS + 3
D_WEIGHT = N_PARAMS
D_CALLS = N_PARAMS + 1
D_STARTS = N_PARAMS + 2

# sigma-length of a phase's first chunk: a chunk that holds two crossings of a switching
# function misses both, and at k_ev = 1e-7 a first chunk of 0.05 lost the grazing end of
# the long creeping stick phase at rtol <= 3e-9 (rings off by 2e-3); from 0.01 the rings
# agree with the kernel's on both benchmark scenes
FIRST_CHUNK = 0.01
MAX_CHUNK = 8.0
MAX_SOLVER_STEPS = 1_000_000  # numbalsoda's mxstep, per call
TINY_INTERVAL = 1e-9  # relative: below it a step is one Euler step (see `_advance`)


def available() -> bool:
    """Whether numbalsoda (the optional ``bench`` extra) is installed, so that the peer can run."""
    return numbalsoda is not None


def unavailable_reason() -> str:
    """Why the peer cannot run ('' if it can)."""
    if available():
        return ""
    return f"numbalsoda is not installed ({_IMPORT_ERROR}); install the 'bench' extra (needs gfortran and cmake)"


if numbalsoda is not None:

    @numba.cfunc(numbalsoda.lsoda_sig, cache=True)
    def _rhs_callback(sigma, u, du, data):
        """`reduced.kernel.rhs` as numbalsoda's C callback; data holds p, the weight w and a call counter."""
        p = numba.carray(data, N_DATA)
        du[0], du[1] = rhs(sigma, u[0], p[D_WEIGHT], p)
        p[D_CALLS] += 1.0

    _RHS_ADDRESS = _rhs_callback.address
    _dop853 = numbalsoda.dop853

    @numba.njit(error_model="numpy")  # x / 0 gives inf or NaN, caught by the bracket tests
    def _advance(sigma, rho, tt, sigma_to, data, rtol, atol):
        """(rho, t, ok) at sigma_to, integrated by numbalsoda's DOP853 from (sigma, rho, t).

        DOP853 gives up on an interval near the rounding of sigma, which the last brackets
        of a switch reach; there one Euler step is exact to rounding (its error is of order
        the interval squared).
        """
        if sigma_to - sigma <= TINY_INTERVAL * max(1.0, abs(sigma_to)):
            f_rho, f_t = rhs(sigma, rho, data[D_WEIGHT], data)
            data[D_CALLS] += 1.0
            return rho + (sigma_to - sigma) * f_rho, tt + (sigma_to - sigma) * f_t, True
        data[D_STARTS] += 1.0
        u0 = np.array([rho, tt])
        t_eval = np.array([sigma, sigma_to])
        usol, ok = _dop853(_RHS_ADDRESS, u0, t_eval, data, rtol, atol, MAX_SOLVER_STEPS)
        return usol[1, 0], usol[1, 1], ok

    @numba.njit(error_model="numpy")  # x / 0 gives inf or NaN, caught by the bracket tests
    def _hermite_guess(kind, sigma, rho, sigma_hi, rho_hi, g_lo, g_hi, data):
        """First guess of the switch from the quintic Hermite interpolant of rho over the chunk (four calls).

        Returns the guess and the slope d g / d sigma of the switching function there.
        """
        w = data[D_WEIGHT]
        h = sigma_hi - sigma
        f0 = rhs(sigma, rho, w, data)[0]
        f1 = rhs(sigma_hi, rho_hi, w, data)[0]
        s0 = second_derivative(sigma, rho, w, data)
        s1 = second_derivative(sigma_hi, rho_hi, w, data)
        data[D_CALLS] += 4.0
        lo, hi = 0.0, 1.0
        u = 0.5
        for _ in range(60):
            u = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
            if not lo < u < hi:
                u = 0.5 * (lo + hi)
            value, _slope = hermite5(u, h, rho, f0, s0, rho_hi, f1, s1)
            g = switching(kind, sigma + u * h, value, data)
            if g == 0.0 or hi - lo < 1e-12:
                break
            if (g > 0.0) == (g_lo > 0.0):
                lo, g_lo = u, g
            else:
                hi, g_hi = u, g
        # d g / d sigma along the interpolant at the guess, by a central difference
        du = 1e-6
        v_plus, _slope = hermite5(u + du, h, rho, f0, s0, rho_hi, f1, s1)
        v_minus, _slope = hermite5(u - du, h, rho, f0, s0, rho_hi, f1, s1)
        g_plus = switching(kind, sigma + (u + du) * h, v_plus, data)
        g_minus = switching(kind, sigma + (u - du) * h, v_minus, data)
        return sigma + u * h, (g_plus - g_minus) / (2.0 * du * h)

    @numba.njit(error_model="numpy")  # x / 0 gives inf or NaN, caught by the bracket tests
    def _locate(kind, sigma, rho, tt, g_lo, sigma_hi, rho_hi, t_hi, g_hi, data, rtol, atol, p):
        """Where switching function `kind` vanishes between sigma and sigma_hi: (sigma, rho, t, ok) there.

        The first trial point is the root of the quintic Hermite interpolant of the chunk,
        the second a Newton step from it (with the interpolant's slope of the switching
        function), then secant steps, each kept inside the bracket (else the bracket's
        Illinois point). Each trial integrates from the bracket's lower end; the end past the
        switch is returned, so that the located state has crossed.
        """
        lo = sigma
        hi = sigma_hi
        r_lo, t_lo = rho, tt
        x, slope = _hermite_guess(kind, sigma, rho, sigma_hi, rho_hi, g_lo, g_hi, data)
        side = 0
        g = g_lo
        x_prev = math.nan
        g_prev = math.nan
        for i in range(200):
            if hi - lo <= 2e-14 * max(1.0, hi):
                break
            if i == 1:
                x_next = x - g / slope  # Newton from the guess, with the interpolant's slope
            elif i > 1:
                x_next = x - g * (x - x_prev) / (g - g_prev) if g != g_prev else math.nan  # secant
            else:
                x_next = x
            step_tol = 1e-14 * max(1.0, abs(x))
            if i > 0 and abs(x_next - x) < step_tol:
                # converged from one side: close the bracket from the other
                x_next = x + 2.0 * step_tol if x == lo else x - 2.0 * step_tol
            if not lo < x_next < hi:  # the Illinois point of the bracket
                x_next = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
                if not lo < x_next < hi:
                    x_next = 0.5 * (lo + hi)
            x_prev, g_prev = x, g
            x = x_next
            r_x, t_x, ok = _advance(lo, r_lo, t_lo, x, data, rtol, atol)
            if not ok:
                return x, r_x, t_x, False
            g = switching(kind, x, r_x, p)
            if g == 0.0:
                return x, r_x, t_x, True
            if (g > 0.0) == (g_lo > 0.0):
                lo, r_lo, t_lo, g_lo = x, r_x, t_x, g
                if side == -1:
                    g_hi *= 0.5
                side = -1
            else:
                hi, rho_hi, t_hi, g_hi = x, r_x, t_x, g
                if side == 1:
                    g_lo *= 0.5
                side = 1
        return hi, rho_hi, t_hi, True

    @numba.njit(error_model="numpy")  # x / 0 gives inf or NaN, caught by the bracket tests
    def _first_switch(state, pin_allowed, sigma, rho, tt, sigma_to, r_to, t_to, data, rtol, atol, p):
        """(ok, sigma, rho, t) of the earliest watched switch in the chunk from sigma to sigma_to (sigma inf if none).

        The kernel's rules (`reduced.kernel.watched_direction`, and a pinning only above
        theta_R), each crossing located by `_locate`.
        """
        has_theta_r = p[P_LOG_THETAR] > -1e300
        first_sigma = math.inf
        first_rho = math.nan
        first_t = math.nan
        for kind in range(N_SWITCHING):
            direction = watched_direction(kind, state, has_theta_r, pin_allowed)
            if direction == UNWATCHED:
                continue
            g0 = switching(kind, sigma, rho, p)
            g1 = switching(kind, sigma_to, r_to, p)
            crossed = (g0 <= 0.0 and g1 > 0.0) if direction == RISING else (g0 > 0.0 and g1 <= 0.0)
            if not crossed:
                continue
            s_x, r_x, t_x, ok = _locate(kind, sigma, rho, tt, g0, sigma_to, r_to, t_to, g1, data, rtol, atol, p)
            if not ok:
                return False, first_sigma, first_rho, first_t
            if kind == SLIP_RATE and has_theta_r and not angle_margin(s_x, r_x, p) > 0.0:
                continue
            if s_x < first_sigma:
                first_sigma, first_rho, first_t = s_x, r_x, t_x
        return True, first_sigma, first_rho, first_t

    @numba.njit(error_model="numpy")  # x / 0 gives inf or NaN, caught by the bracket tests
    def _peer_run(p, q, radii):
        """The stick-slip run with numbalsoda's DOP853; fills ``radii`` with the pinning radii.

        Returns (pinning radii found, events, right-hand-side calls, DOP853 starts, ok).
        """
        rtol = q[Q_RTOL]
        atol = q[Q_ATOL]
        sigma_end = q[Q_SIGMA_END]
        acc_rtol = q[Q_ACC_RTOL]
        max_events = min(int(q[Q_MAX_EVENTS]), radii.size)
        pinned_stick = p[P_W_STICK] == 0.0
        data = np.zeros(N_DATA)
        data[:N_PARAMS] = p
        state = initial_state(p)
        data[D_WEIGHT] = friction_weight(state, p)
        sigma = 0.0
        rho = 0.0
        tt = 0.0
        n_radii = 0
        if state == STICK:
            radii[0] = 1.0
            n_radii = 1
        events = 0
        pin_allowed = True
        depinning_radii = np.zeros(3)
        depinnings = np.int64(0)
        chunk_of_state = np.full(3, FIRST_CHUNK)
        chunk = FIRST_CHUNK
        while sigma < sigma_end:
            if events >= max_events:
                return n_radii, events, data[D_CALLS], data[D_STARTS], False
            switched = False
            if state == STICK and pinned_stick:
                sigma, tt, switched = pinned_stick_phase(sigma, rho, tt, sigma_end, p)
                if not switched:
                    break
            else:
                sigma_to = min(sigma + chunk, sigma_end)
                r_to, t_to, ok = _advance(sigma, rho, tt, sigma_to, data, rtol, atol)
                if not ok:
                    return n_radii, events, data[D_CALLS], data[D_STARTS], False
                ok, first_sigma, first_rho, first_t = _first_switch(
                    state, pin_allowed, sigma, rho, tt, sigma_to, r_to, t_to, data, rtol, atol, p
                )
                if not ok:
                    return n_radii, events, data[D_CALLS], data[D_STARTS], False
                switched = first_sigma < math.inf
                if switched:
                    chunk_of_state[state] = max(0.5 * (first_sigma - sigma), FIRST_CHUNK)
                    sigma, rho, tt = first_sigma, first_rho, first_t
                else:
                    sigma, rho, tt = sigma_to, r_to, t_to
                    chunk = min(2.0 * chunk, MAX_CHUNK)
            if switched:
                events += 1
                if state == STICK:
                    depinnings, r_acc = accumulation(depinning_radii, depinnings, math.exp(rho), acc_rtol)
                    if not math.isnan(r_acc):
                        pin_allowed = False
                    state = SLIP
                else:
                    state = STICK
                    radii[n_radii] = math.exp(rho)
                    n_radii += 1
                data[D_WEIGHT] = friction_weight(state, p)
                chunk = chunk_of_state[state]
        return n_radii, events, data[D_CALLS], data[D_STARTS], True


def _require():
    if not available():
        raise RuntimeError(unavailable_reason())


def peer_rings(scene: Scene, rtol: float = 1e-10, atol: float | None = None) -> dict:
    """Pinning radii of one run of the peer (numbalsoda's DOP853), as ``run_summary`` gives them.

    ``atol`` defaults to min(1e-12, rtol / 100), as the work-precision comparison sets ours.
    Returns a dict with ``radius_pin`` (outermost first), ``events``, ``nfev``
    (right-hand-side calls), ``starts`` (calls of numbalsoda's DOP853, each a fresh start)
    and ``ok`` (False if numbalsoda failed or the event limit was reached).
    """
    _require()
    atol = min(1e-12, rtol * 1e-2) if atol is None else atol
    p, q = kernel_inputs(scene, Numerics(rtol=rtol, atol=atol))
    radii = np.empty(int(q[Q_MAX_EVENTS]) + 1)
    n, events, calls, starts, ok = _peer_run(p, q, radii)
    return {
        "radius_pin": radii[:n].copy(),
        "events": int(events),
        "nfev": int(calls),
        "starts": int(starts),
        "ok": bool(ok),
    }


@contextlib.contextmanager
def quiet_solver():
    """Silence what numbalsoda's Fortran writes to standard output (its stiffness notes).

    The Fortran code writes to file descriptor 1, past Python's `sys.stdout`; time a run
    inside this, not around each call (redirecting costs microseconds).
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def peer_work_precision(
    scene: Scene, rtols, repeats: int = 20, reference: np.ndarray | None = None, first_rings: int | None = None
) -> list[tuple[float, float, float]]:
    """Work-precision points of the peer: per rtol, (rtol, median seconds of a run, ring error).

    ``reference`` holds the reference pinning radii (default: the kernel's tight run,
    `benchmarks.REFERENCE_NUMERICS`, as the report's other integrators); the error is
    `ring_error` of the first ``first_rings`` radii (all if None), inf if the ring count
    differs or the run failed.
    """
    _require()
    if reference is None:
        reference = run_summary(scene, REFERENCE_NUMERICS)["radius_pin"]
    points = []
    with quiet_solver():
        for rtol in rtols:
            result = peer_rings(scene, float(rtol))
            error = ring_error(result["radius_pin"], reference, first_rings) if result["ok"] else math.inf
            seconds = median_time(lambda rtol=rtol: peer_rings(scene, float(rtol)), repeats)
            points.append((float(rtol), seconds, error))
    return points


#: rtols tried for each contender, loosest first (half decades)
RTOL_LADDER = tuple(float(10.0**-e) for e in np.arange(5.0, 13.01, 0.5))
#: the benchmark's reference: tighter than `REFERENCE_NUMERICS`, whose ring radii are off by
#: up to 7e-10 at k_ev = 1e-7 (against rtol 1e-14), too close to the 1e-9 target
PEER_REFERENCE_NUMERICS = Numerics(rtol=1e-14, atol=1e-16, max_step=0.2)
#: the scenes of the benchmark: the default, and many rings at a small k_ev (14 stick phases)
PEER_SCENES = {"default": Scene(), "k_ev=1e-7 (14 rings)": Scene(k_ev=1e-7)}


def _kernel_run(scene, rtol):
    numerics = Numerics(rtol=rtol, atol=min(1e-12, rtol * 1e-2))
    return lambda: run_kernel(scene, numerics)


def _loosest(error_of, target):
    """The loosest rtol of `RTOL_LADDER` at which error_of(rtol) <= target, and that error."""
    for rtol in RTOL_LADDER:
        error = error_of(rtol)
        if error <= target:
            return rtol, error
    return math.nan, math.inf


def benchmark_peer(
    scenes: dict | None = None, targets=(1e-6, 1e-9), repeats: int = 200, first_rings: int = 5
) -> list[dict]:
    """The kernel against the peer at equal ring accuracy (a work-precision comparison).

    For each scene and target accuracy, each contender runs at the loosest rtol of
    `RTOL_LADDER` whose ring error (the largest relative error of the first `first_rings`
    pinning radii, with the same ring count, against `PEER_REFERENCE_NUMERICS`) is within
    the target; the two are then timed at those rtols in one loop, alternating (and
    alternating which goes first), and compared by their median times. Returns one dict
    per scene and target.
    """
    _require()
    scenes = PEER_SCENES if scenes is None else scenes
    rows = []
    with quiet_solver():
        for label, scene in scenes.items():
            reference = run_summary(scene, PEER_REFERENCE_NUMERICS)["radius_pin"]

            def ours_error(rtol, scene=scene, reference=reference):
                radii = run_summary(scene, Numerics(rtol=rtol, atol=min(1e-12, rtol * 1e-2)))["radius_pin"]
                return ring_error(radii, reference, first_rings)

            def peer_error(rtol, scene=scene, reference=reference):
                result = peer_rings(scene, rtol)
                return ring_error(result["radius_pin"], reference, first_rings) if result["ok"] else math.inf

            for target in targets:
                ours_rtol, ours_err = _loosest(ours_error, target)
                peer_rtol, peer_err = _loosest(peer_error, target)
                row = {"scene": label, "target": target, "rings": reference.size}
                row.update(kernel_rtol=ours_rtol, kernel_error=ours_err, peer_rtol=peer_rtol, peer_error=peer_err)
                runs = {}
                if math.isfinite(ours_rtol):
                    runs["kernel"] = _kernel_run(scene, ours_rtol)
                if math.isfinite(peer_rtol):
                    runs["peer"] = lambda scene=scene, rtol=peer_rtol: peer_rings(scene, rtol)
                times = {name: [] for name in runs}
                for func in runs.values():
                    func()  # compiled and warm
                budget = time.perf_counter() + 60.0
                for i in range(repeats):
                    for name in runs if i % 2 else reversed(list(runs)):
                        start = time.perf_counter()
                        runs[name]()
                        times[name].append(time.perf_counter() - start)
                    if time.perf_counter() > budget:
                        break
                for name in ("kernel", "peer"):
                    row[f"{name}_s"] = float(np.median(times[name])) if times.get(name) else math.nan
                row["repeats"] = i + 1
                row["peer_nfev"] = peer_rings(scene, peer_rtol)["nfev"] if math.isfinite(peer_rtol) else 0
                row["kernel_nfev"] = int(_kernel_run(scene, ours_rtol)()[1][I_RHS_EVALS]) if runs.get("kernel") else 0
                row["ratio"] = row["peer_s"] / row["kernel_s"]
                rows.append(row)
    return rows


def format_peer_benchmark(rows: list[dict]) -> str:
    """The peer benchmark as a text table: contender, rtol, ring error reached, median time, ratio."""
    lines = [
        "ring accuracy: largest relative error of the first five pinning radii against the kernel at rtol 1e-14",
        f"{'scene':<22}{'target':>8}  {'contender':<28}{'rtol':>8}{'ring error':>12}{'rhs calls':>11}"
        f"{'median':>12}{'time / kernel':>15}",
    ]
    for row in rows:
        for name, title in (("kernel", "reduced (DOP853+Rodas4)"), ("peer", "numbalsoda dop853 (numba)")):
            seconds = row[f"{name}_s"]
            lines.append(
                f"{row['scene']:<22}{row['target']:>8.0e}  {title:<28}{row[f'{name}_rtol']:>8.0e}"
                f"{row[f'{name}_error']:>12.1e}{row[f'{name}_nfev']:>11d}{1e3 * seconds:>9.3f} ms"
                f"{seconds / row['kernel_s']:>14.2f}x"
            )
    return "\n".join(lines)
