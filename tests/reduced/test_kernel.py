"""The compiled kernel: its Runge-Kutta table, interpolant and order, and what it reports.

These tests look inside `reduced.kernel` (its private modules), as the kernel's own tests.
"""

import dataclasses
import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import DOP853, solve_ivp

from reduced import Numerics, Scene, run_kernel, run_summary
from reduced.kernel import _dop853, _events, _inversion, _layout, _model, _stepper
from reduced.kernel import _machine as _kernel
from reduced.simulate import invariant_error, kernel_inputs

ROOT = Path(__file__).resolve().parents[2]

# scenes run as plain Python: two-state friction with finite alpha, a pinned line
# (closed-form stick phases), a run whose switches accumulate (Aitken extrapolation) and
# a stiff free line (Rodas4 outside stick phases), and cycles finer than the resolution
# (averaged: the held line). Not a line on its quasi-static line at k_ev ~ 1e-10 (refused
# depinnings): there |d f_rho / d rho| ~ 1e9 amplifies the compiled code's last-bit
# differences from Python's (e.g. 1e-11 in rho, 35 in the second derivative), and plain
# Python's math.exp overflows on trial steps that numba's gives inf and rejects
PYTHON_SCENES = {
    "default": Scene(),
    "pinned": Scene(alpha=float("inf")),
    "accumulating": Scene(theta_r=0.3, k_ev=0.01),
    "stiff-free-line": Scene(theta_r=0.0, alpha=0.0, k_ev=5e-6),  # free-line rate 1.4e4
    "averaged-cycles": Scene(theta_r=0.3996, alpha=float("inf"), k_ev=1e-5),  # Eq. 15: 3.3e-4 R
}


def test_dop853_table_is_scipys():
    for name in ("A", "B", "C", "E3", "E5"):
        np.testing.assert_array_equal(getattr(_dop853, name), getattr(DOP853, name))
    # the stepper judges a trial step before evaluating the derivative at its end, which
    # the error estimates do not weigh
    assert DOP853.E3[-1] == DOP853.E5[-1] == 0.0


def test_dense_output_table_is_scipys():
    from scipy.integrate._ivp import dop853_coefficients as scipy_table

    n = scipy_table.N_STAGES
    np.testing.assert_array_equal(_dop853.A_EXTRA, scipy_table.A[n + 1 :])
    np.testing.assert_array_equal(_dop853.C_EXTRA, scipy_table.C[n + 1 :])
    np.testing.assert_array_equal(_dop853.D, scipy_table.D)
    assert _stepper.N_STAGES_EXTENDED == scipy_table.N_STAGES_EXTENDED
    assert _stepper.N_DENSE == scipy_table.INTERPOLATOR_POWER


def _step_across_first_pinning():
    """One DOP853 step (1.5 times the kernel's distance) across the default scene's first pinning.

    Returns the step's data, its dense output, and scipy's DOP853 at rtol 1e-13 with the
    SLIP_RATE switch as a terminal event over the same interval (the reference).
    """
    p, q = kernel_inputs(Scene(), Numerics())
    table, _info = _kernel.integrate(p, q)
    state = table[:, _layout.COL_STATE]
    i = next(i for i in range(2, len(state)) if state[i] == _layout.STICK and state[i - 1] == _layout.SLIP)
    sigma, rho, t = table[i - 2, :3]  # the start of the step in which the line pinned
    h = 1.5 * (table[i, _layout.COL_SIGMA] - sigma)
    k_rho = np.empty(_stepper.N_STAGES_EXTENDED)
    k_t = np.empty(_stepper.N_STAGES_EXTENDED)
    dense_rho = np.empty(_stepper.N_DENSE)
    dense_t = np.empty(_stepper.N_DENSE)
    evals = np.zeros(1, dtype=np.int64)
    f_rho, f_t = _model.rhs(sigma, rho, 1.0, p)
    new_rho, new_t = _stepper.dop853_step(sigma, rho, t, f_rho, f_t, h, 1.0, p, k_rho, k_t, evals)
    new_f_rho, new_f_t = _model.rhs(sigma + h, new_rho, 1.0, p)
    _stepper.dense_output(
        sigma, rho, t, h, new_rho, new_t, new_f_rho, new_f_t, 1.0, p, k_rho, k_t, dense_rho, dense_t, evals
    )

    def pinning(s, y):
        return _model.switching(_layout.SLIP_RATE, s, y[0], p)

    pinning.terminal = True
    reference = solve_ivp(
        lambda s, y: np.array(_model.rhs(s, y[0], 1.0, p)),
        (sigma, sigma + h),
        [rho, t],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        events=pinning,
        dense_output=True,
    )
    step = {"p": p, "sigma": sigma, "rho": rho, "t": t, "h": h, "f_rho": f_rho, "f_t": f_t}
    step.update(new_rho=new_rho, new_t=new_t, k_rho=k_rho, k_t=k_t, evals=evals)
    step.update(g0=pinning(sigma, [rho]), g1=pinning(sigma + h, [new_rho]))
    return step, dense_rho, dense_t, reference


def test_dense_output_and_the_switch_on_it_agree_with_a_tight_run():
    step, dense_rho, dense_t, reference = _step_across_first_pinning()
    sigma, h, p = step["sigma"], step["h"], step["p"]
    # the 7th-order interpolant inside the step, against the tight run (measured: 1e-11)
    for u in (0.25, 0.5, 0.75):
        exact = reference.sol(sigma + u * h)
        assert abs(_stepper.dense_value(u, step["rho"], dense_rho) - exact[0]) < 1e-10
        assert abs(_stepper.dense_value(u, step["t"], dense_t) - exact[1]) < 1e-10
    sigma_switch = reference.t_events[0][0]
    rho_switch, t_switch = reference.y_events[0][0]

    def dense_switch(coefficients):
        u = _events._dense_root(_layout.SLIP_RATE, sigma, h, step["g0"], step["g1"], step["rho"], 0.0, coefficients, p)
        return sigma + u * h

    # the switch on the dense output alone (measured: 1.3e-9; the pinning is the angle's flat
    # maximum, so the switch moves far for a small error of rho)
    assert abs(dense_switch(dense_rho) - sigma_switch) < 1e-7
    # a wrong interpolant misses it: the cubic Hermite part alone (measured: 4e-5)
    cubic = dense_rho.copy()
    cubic[3:] = 0.0
    assert abs(dense_switch(cubic) - sigma_switch) > 1e-6
    # refined on re-taken steps, the switch carries the integrator's accuracy (measured: 4e-12)
    tau, rho_at, t_at = _events.locate(
        _layout.SLIP_RATE,
        sigma,
        step["rho"],
        step["t"],
        step["f_rho"],
        step["f_t"],
        h,
        step["new_rho"],
        step["new_t"],
        step["g0"],
        step["g1"],
        1.0,
        p,
        step["k_rho"],
        step["k_t"],
        dense_rho,
        dense_t,
        step["evals"],
    )
    assert abs(sigma + tau - sigma_switch) < 1e-10
    assert abs(rho_at - rho_switch) < 1e-10 and abs(t_at - t_switch) < 1e-10
    # the located state has crossed: the line pins there
    assert _model.switching(_layout.SLIP_RATE, sigma + tau, rho_at, p) <= 0.0


def test_quintic_hermite_reproduces_a_quintic():
    # the interpolant is exact for polynomials of degree 5
    coeff = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 0.25])
    poly = np.polynomial.Polynomial(coeff)
    d1, d2 = poly.deriv(1), poly.deriv(2)
    a, b = 0.2, 1.7
    h = b - a
    for u in np.linspace(0, 1, 7):
        value, slope = _inversion.hermite5(u, h, poly(a), d1(a), d2(a), poly(b), d1(b), d2(b))
        assert abs(value - poly(a + u * h)) < 1e-13
        assert abs(slope / h - d1(a + u * h)) < 1e-12


def _fixed_step_solution(p, length, n_steps):
    """(rho, t) after n_steps equal DOP853 steps over sigma in [0, length], in slip (w = 1)."""
    k_rho = np.empty(_stepper.N_STAGES)
    k_t = np.empty(_stepper.N_STAGES)
    evals = np.zeros(1, dtype=np.int64)
    h = length / n_steps
    sigma, rho, t = 0.0, 0.0, 0.0
    for i in range(n_steps):
        f_rho, f_t = _model.rhs(sigma, rho, 1.0, p)
        rho, t = _stepper.dop853_step(sigma, rho, t, f_rho, f_t, h, 1.0, p, k_rho, k_t, evals)
        sigma = (i + 1) * h
    assert evals[0] == (_stepper.N_STAGES - 1) * n_steps
    return np.array([rho, t])


def test_dop853_step_is_of_order_8():
    # theta_r = theta_e: the line slips from deposition on, and the slip phase is smooth.
    # Fixed steps over V from 1 to e^-4, against scipy's DOP853 at tight tolerances
    # (accurate to ~1e-13, below the smallest error fitted, ~1e-11).
    p, _q = kernel_inputs(Scene(theta_r=0.4, k_ev=1e-2), Numerics())
    length = 4.0
    reference = solve_ivp(
        lambda s, y: np.array(_model.rhs(s, y[0], 1.0, p)),
        (0.0, length),
        [0.0, 0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
    ).y[:, -1]
    n_steps = np.array([12, 16, 24, 32])
    errors = [np.max(np.abs(_fixed_step_solution(p, length, n) - reference)) for n in n_steps]
    slope = np.polyfit(np.log(length / n_steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(8.0, abs=0.5)
    # the fitted errors lie in the asymptotic range, above the reference's accuracy
    assert 1e-12 < errors[-1] < errors[0] < 1e-6


def _fixed_rosenbrock_solution(p, w, length, n_steps):
    """(rho, t) after n_steps equal Rodas4 steps over sigma in [0, length] at friction weight w."""
    k_rho = np.empty(_stepper.N_ROS_STAGES)
    k_t = np.empty(_stepper.N_ROS_STAGES)
    evals = np.zeros(1, dtype=np.int64)
    h = length / n_steps
    sigma, rho, t = 0.0, 0.0, 0.0
    for i in range(n_steps):
        f_rho, f_t = _model.rhs(sigma, rho, w, p)
        rho, t, _err_rho, _err_t = _stepper.rosenbrock_step(sigma, rho, t, f_rho, f_t, h, w, p, k_rho, k_t, evals)
        sigma = (i + 1) * h
    assert evals[0] == (_stepper.N_ROS_STAGES - 1) * n_steps
    return np.array([rho, t])


def test_rodas4_step_is_of_order_4():
    # the smooth slip phase of test_dop853_step_is_of_order_8, against the same reference
    p, _q = kernel_inputs(Scene(theta_r=0.4, k_ev=1e-2), Numerics())
    length = 4.0
    reference = solve_ivp(
        lambda s, y: np.array(_model.rhs(s, y[0], 1.0, p)),
        (0.0, length),
        [0.0, 0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
    ).y[:, -1]
    n_steps = np.array([16, 24, 32, 48])
    errors = [np.max(np.abs(_fixed_rosenbrock_solution(p, 1.0, length, n) - reference)) for n in n_steps]
    slope = np.polyfit(np.log(length / n_steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.5)  # measured: 4.26
    assert 1e-10 < errors[-1] < errors[0] < 1e-4


def test_rodas4_jacobian_and_dense_output():
    p, _q = kernel_inputs(Scene(k_ev=1e-2), Numerics())
    w = p[_layout.P_W_STICK]
    # the analytic Jacobian against central differences of the right-hand side
    sigma, rho, eps = 0.3, -0.01, 1e-6
    a, a_sigma, v_over_r = _model.rho_jacobian(sigma, rho, w, p)
    d_rho = (_model.rhs(sigma, rho + eps, w, p)[0] - _model.rhs(sigma, rho - eps, w, p)[0]) / (2 * eps)
    d_sigma = (_model.rhs(sigma + eps, rho, w, p)[0] - _model.rhs(sigma - eps, rho, w, p)[0]) / (2 * eps)
    assert a == pytest.approx(d_rho, rel=1e-7) and a_sigma == pytest.approx(d_sigma, rel=1e-7)
    assert v_over_r == pytest.approx(_model.rhs(sigma, rho, w, p)[1], rel=1e-15)
    # the dense output is of order 3: its error at mid-step falls as h^4 (measured: 3.7e-7 at h = 0.1)
    exact = solve_ivp(
        lambda s, y: np.array(_model.rhs(s, y[0], w, p)),
        (0.0, 0.2),
        [0.0, 0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        dense_output=True,
    ).sol
    steps = np.array([0.2, 0.1, 0.05])
    errors = []
    for h in steps:
        k_rho = np.empty(_stepper.N_ROS_STAGES)
        k_t = np.empty(_stepper.N_ROS_STAGES)
        f_rho, f_t = _model.rhs(0.0, 0.0, w, p)
        evals = np.zeros(1, dtype=np.int64)
        new_rho, new_t, _e_rho, _e_t = _stepper.rosenbrock_step(0.0, 0.0, 0.0, f_rho, f_t, h, w, p, k_rho, k_t, evals)
        dense_rho = np.empty(_stepper.N_DENSE)
        dense_t = np.empty(_stepper.N_DENSE)
        _stepper.rosenbrock_dense_output(0.0, 0.0, new_rho, new_t, k_rho, k_t, dense_rho, dense_t)
        assert _stepper.dense_value(1.0, 0.0, dense_rho) == pytest.approx(new_rho, rel=1e-14)
        assert _stepper.dense_value(0.0, 0.0, dense_rho) == 0.0
        errors.append(abs(_stepper.dense_value(0.5, 0.0, dense_rho) - exact(0.5 * h)[0]))
        errors[-1] = max(errors[-1], abs(_stepper.dense_value(0.5, 0.0, dense_t) - exact(0.5 * h)[1]))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.3)
    assert errors[1] < 1e-6


def test_the_angular_coordinates_are_the_same_model():
    # a slip of a slowly drying drop in z = ln(theta_e / theta): the same vector field,
    # switching function and Jacobian as in rho, at the same point
    p, _q = kernel_inputs(Scene(theta_r=0.2, alpha=math.inf, k_ev=1e-8), Numerics())
    assert _kernel.angular_slips(p)
    pz = p.copy()
    pz[_layout.P_ANGULAR] = 1.0
    w = p[_layout.P_W_SLIP]
    sigma, rho = 0.45, -0.1  # theta = 0.4 e^-0.15, well inside (theta_R, theta_e)
    z = _model.state_variable(sigma, rho, pz)
    assert z == pytest.approx(math.log(0.4 / (0.4 * math.exp(-sigma - 3 * rho))), rel=1e-12)
    assert _model.state_rho(sigma, z, pz) == pytest.approx(rho, abs=1e-15)
    f_rho, f_t = _model.rhs(sigma, rho, w, p)
    f_z, f_t_z = _model.rhs(sigma, z, w, pz)
    assert f_z == pytest.approx(1.0 + 3.0 * f_rho, rel=1e-12) and f_t_z == pytest.approx(f_t, rel=1e-12)
    assert _model.rho_slope(f_z, pz) == pytest.approx(f_rho, rel=1e-12)
    assert _model.log_theta_slope(f_z, pz) == pytest.approx(-1.0 - 3.0 * f_rho, rel=1e-12)
    assert _model.second_derivative(sigma, z, w, pz) == pytest.approx(
        _model.second_derivative(sigma, rho, w, p), rel=1e-10
    )
    g = _model.switching(_layout.SLIP_RATE, sigma, rho, p)
    assert _model.switching(_layout.SLIP_RATE, sigma, z, pz) == pytest.approx(g, rel=1e-12)
    assert _model.angle_margin(sigma, z, pz) == pytest.approx(_model.angle_margin(sigma, rho, p), rel=1e-12)
    # the angular Jacobian against central differences of the angular right-hand side
    eps = 1e-7
    a, a_sigma, v_over_r = _model.rho_jacobian(sigma, z, w, pz)
    d_z = (_model.rhs(sigma, z + eps, w, pz)[0] - _model.rhs(sigma, z - eps, w, pz)[0]) / (2 * eps)
    d_sigma = (_model.rhs(sigma + eps, z, w, pz)[0] - _model.rhs(sigma - eps, z, w, pz)[0]) / (2 * eps)
    assert a == pytest.approx(d_z, rel=1e-6) and a_sigma == pytest.approx(d_sigma, rel=1e-6)
    assert v_over_r == pytest.approx(f_t, rel=1e-12)
    # near theta_e the gap keeps its digits in z: at z = 1e-12 rho's difference of squares
    # has ~4 significant digits left, z's all of them
    z_near = 1e-12
    rho_near = _model.state_rho(sigma, z_near, pz)
    in_rho = 3.0 * _model._capillary_term(sigma, rho_near, p) * w
    in_z = _model.switching(_layout.SLIP_RATE, sigma, z_near, pz) + (1.0 - 0.75 * w)
    gap = -p[_layout.P_THETAE2] * math.expm1(-2 * z_near)
    big_r = math.exp(rho_near)
    t2 = p[_layout.P_THETAE2] - gap
    assert in_z == pytest.approx(3.0 * p[_layout.P_B] * t2 * gap * big_r * w, rel=1e-13)
    assert in_rho != pytest.approx(in_z, rel=1e-8)  # rho's gap: measured 6.8e-5 off


def test_a_stiff_creeping_stick_is_integrated_implicitly():
    # k_ev = 1e-6, alpha = 0.01: the stuck line relaxes to its slow solution at a rate
    # |d f_rho/d rho| ~ 6.7e4 and then creeps at theta just below theta_e, with d theta/dt
    # ~ -1e-6 (theta keeps falling: with theta_R = 0 the line never depins). Against scipy's
    # Radau (implicit, analytic Jacobian) at rtol 1e-13 over sigma in [0, 3].
    scene = Scene(theta_r=0.0, alpha=0.01, k_ev=1e-6)
    p, q = kernel_inputs(scene, Numerics())
    table, info = _kernel.integrate(p, q)
    w = p[_layout.P_W_STICK]
    reference = solve_ivp(
        lambda s, y: np.array(_model.rhs(s, y[0], w, p)),
        (0.0, 3.0),
        [0.0, 0.0],
        method="Radau",
        rtol=1e-13,
        atol=1e-15,
        jac=lambda s, y: np.array([[_model.rho_jacobian(s, y[0], w, p)[0], 0.0], [-np.exp(-s - y[0]), 0.0]]),
        dense_output=True,
    ).sol
    rows = table[(table[:, _layout.COL_SIGMA] > 0.0) & (table[:, _layout.COL_SIGMA] < 3.0)]
    assert np.all(table[:, _layout.COL_STATE] == _layout.STICK)
    exact = reference(rows[:, _layout.COL_SIGMA])
    np.testing.assert_allclose(rows[:, _layout.COL_RHO], exact[0], rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(rows[:, _layout.COL_TIME], exact[1], rtol=0.0, atol=1e-10)
    margins = [_model.stick_rate_margin(s, r, p) for s, r in rows[:, :2]]
    assert max(margins) < -1e-6
    # the stiff stretch takes few steps: DOP853 alone needed 43260 (at its stability boundary)
    assert info[_layout.I_STEPS] < 1000


def test_small_k_ev_takes_few_steps_and_no_spurious_stick_phases():
    # k_ev = 1e-7, alpha = 100: 14 stick phases at every tolerance; DOP853 alone, bound by
    # stability in the long creeping stick, took 3499 steps at rtol 1e-10 (measured: 982)
    # and broke the stick into hundreds of phases at rtol 1e-6
    scene = Scene(k_ev=1e-7)
    for rtol, most_steps in ((1e-6, 300), (1e-10, 1500)):
        numerics = Numerics(rtol=rtol, atol=rtol * 1e-2)
        _table, info = _kernel.integrate(*kernel_inputs(scene, numerics))
        assert info[_layout.I_STEPS] < most_steps
        assert run_summary(scene, numerics)["stick_phase_count"] == 14


_PYTHON_RUN = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import reduced.kernel
    from reduced import Numerics, Scene
    from reduced.kernel import _events, _model, _stepper
    from reduced.kernel import _machine as _kernel
    from reduced.simulate import kernel_inputs

    # with NUMBA_DISABLE_JIT=1 the kernel is plain Python that looks its callees up in the
    # module globals at call time: count every call of the right-hand side there
    calls = {"rhs": 0, "second_derivative": 0}
    for name in calls:
        original = getattr(_model, name)

        def counted(*args, _name=name, _original=original):
            calls[_name] += 1
            return _original(*args)

        holders = [m for m in list(sys.modules.values()) if getattr(m, name, None) is original]
        assert {_model, _stepper, _events, _kernel, reduced.kernel} >= set(holders), holders
        for module in holders:
            setattr(module, name, counted)

    out = {}
    for label, fields in json.loads(sys.argv[1]).items():
        for name in calls:
            calls[name] = 0
        table, info = _kernel.integrate(*kernel_inputs(Scene(**fields), Numerics()))
        out[label] = {"calls": dict(calls), "info": info.tolist(), "table": table.tolist()}
    print(json.dumps(out))
    """
)


@pytest.fixture(scope="module")
def python_runs():
    """The kernel run as plain Python (NUMBA_DISABLE_JIT=1) with counted rhs calls, per scene."""
    scenes = json.dumps({label: dataclasses.asdict(scene) for label, scene in PYTHON_SCENES.items()})
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    result = subprocess.run(
        [sys.executable, "-c", _PYTHON_RUN, scenes], capture_output=True, text=True, cwd=ROOT, env=env, timeout=300
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


@pytest.mark.parametrize("label", list(PYTHON_SCENES))
def test_rhs_evaluations_count_every_call(python_runs, label):
    # one evaluation is one call of _model.rhs or _model.second_derivative
    run = python_runs[label]
    assert run["calls"]["rhs"] > 0 and run["calls"]["second_derivative"] > 0
    assert run["info"][_layout.I_RHS_EVALS] == sum(run["calls"].values())


@pytest.mark.parametrize("label", list(PYTHON_SCENES))
def test_compiled_kernel_is_its_source(python_runs, label):
    # numba's cache does not notice edits of a kernel module a cached function calls from
    # another file; a stale cache would make the compiled kernel differ from its source
    table, info = _kernel.integrate(*kernel_inputs(PYTHON_SCENES[label], Numerics()))
    run = python_runs[label]
    assert table.shape == np.shape(run["table"]), "stale numba cache? delete reduced/kernel/__pycache__/*.nb[ic]"
    np.testing.assert_allclose(table, run["table"], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(info, run["info"], rtol=1e-12)


# the constant-angle limits: a line that never pins (constant friction, or theta_R =
# theta_e), on a drop that dries slowly; DOP853 alone, at its stability boundary, ended
# each of them as MAX_STEPS after 200,000 steps at k_ev = 1e-8
CONSTANT_ANGLE_SCENES = (
    Scene(theta_r=0.0, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.2, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.4, alpha=float("inf"), k_ev=1e-8),
    Scene(theta_0=0.1, theta_r=0.0, alpha=0.0, k_ev=1e-8),
)


@pytest.mark.parametrize("scene", CONSTANT_ANGLE_SCENES, ids=lambda s: f"theta0={s.theta_0},alpha={s.alpha}")
def test_a_stiff_free_line_dries_at_the_equilibrium_angle(scene):
    # Quasi-static limit (k_ev -> 0): the line keeps theta = theta_e, so R^3 = theta_0 V /
    # theta_e, and with dt = -dV / R the drying time is 1.5 (theta_e / theta_0)^(1/3)
    # (1.5 for theta_0 = theta_e; a pinned line dries in 1). The finite-k_ev correction is
    # of order k_ev (measured at theta_0 = theta_e: 3.7e-6 at k_ev = 1e-6, 4e-8 at 1e-8;
    # 5.5e-7 at theta_0 = theta_e / 4, k_ev = 1e-8).
    p, q = kernel_inputs(scene, Numerics())
    table, info = _kernel.integrate(p, q)
    assert info[_layout.I_OUTCOME] == _layout.COMPLETED
    assert info[_layout.I_METHOD] == _layout.RODAS4_IN_EVERY_STATE
    assert 0 < info[_layout.I_STIFF_STEPS] <= info[_layout.I_STEPS] < 2000
    exact = 1.5 * (scene.theta_e / scene.theta_0) ** (1.0 / 3.0)
    assert table[-1, _layout.COL_TIME] == pytest.approx(exact, abs=100 * scene.k_ev)
    # while R is large the angle is theta_e to O(k_ev / R)
    sigma, rho = table[:, _layout.COL_SIGMA], table[:, _layout.COL_RHO]
    late = (sigma > 1.0) & (rho > -3.0)
    log_angle = np.log(scene.theta_0) - sigma[late] - 3.0 * rho[late]
    np.testing.assert_allclose(log_angle, np.log(scene.theta_e), rtol=0.0, atol=1e-6)


def test_a_stiff_free_line_agrees_with_the_explicit_method_where_both_finish():
    # k_ev = 1e-6, constant friction: DOP853 alone finishes (in ~32,000 steps at its
    # stability boundary); the scene's own method (Rodas4 in the long stiff phase) in ~900
    scene = Scene(theta_r=0.0, alpha=0.0, k_ev=1e-6)
    p, q = kernel_inputs(scene, Numerics())
    explicit = p.copy()
    explicit[_layout.P_FREE_RATE] = 0.0  # below STIFF_SCENE_RATE: DOP853 outside stick phases
    table, info = _kernel.integrate(p, q)
    ref, ref_info = _kernel.integrate(explicit, q)
    assert ref_info[_layout.I_METHOD] == _layout.RODAS4_IN_STICK and ref_info[_layout.I_STIFF_STEPS] == 0
    assert ref_info[_layout.I_STEPS] > 20 * info[_layout.I_STEPS]
    assert table[-1, _layout.COL_TIME] == pytest.approx(ref[-1, _layout.COL_TIME], rel=1e-9)
    # ln R against ln V, interpolated linearly on the explicit run's samples where they are
    # dense (its steps bound by stability, R > 0.05 R0)
    inner = table[:, _layout.COL_RHO] > -3.0
    rho = np.interp(table[inner, _layout.COL_SIGMA], ref[:, _layout.COL_SIGMA], ref[:, _layout.COL_RHO])
    np.testing.assert_allclose(table[inner, _layout.COL_RHO], rho, rtol=0.0, atol=1e-7)


def test_the_method_is_chosen_by_the_scene():
    # the default scene's free line relaxes at 6 B theta_e^4 = 68 per unit ln V: below
    # STIFF_SCENE_RATE, so DOP853 outside stick phases (the method of every earlier run)
    p, _q = kernel_inputs(Scene(), Numerics())
    b = p[_layout.P_B]
    assert p[_layout.P_FREE_RATE] == pytest.approx(6.0 * b * 0.4**4, rel=1e-15)
    # B = (pi theta_0 / 4)^(1/3) / (6 C theta_e^3 k_ev theta_0) = 442.5 (Scene.capillary_speed / theta_0)
    assert p[_layout.P_FREE_RATE] == pytest.approx(67.98, rel=1e-3)
    assert _kernel.method_of(p) == _layout.RODAS4_IN_STICK
    # k_ev scales the rate as 1 / k_ev; a pinned line (alpha = inf) still slips freely
    for k_ev, family in ((1e-4, _layout.RODAS4_IN_STICK), (1e-5, _layout.RODAS4_IN_EVERY_STATE)):
        p, _q = kernel_inputs(Scene(k_ev=k_ev, alpha=float("inf")), Numerics())
        assert _kernel.method_of(p) == family
    # theta_R = theta_e: the line can never pin
    assert not _kernel.pinning_possible(kernel_inputs(Scene(theta_r=0.4), Numerics())[0])
    assert _kernel.pinning_possible(kernel_inputs(Scene(theta_r=0.4 * (1 - 1e-9)), Numerics())[0])


# alpha = 1.4e-3 on a slowly drying drop: the line relaxes ~1e9 times faster than the drop
# dries and lies on its quasi-static line, 3 (1/4 + B X) w = 1 within ~1e-10, so within
# its own error of the stick rate's zero. Before the quasi-static test of a depinning
# (`_events.first_switch`) it switched between stick and slip nearly every step: 599
# switches at rtol 1e-8, 671 at 1e-6, 1615 at 1e-12 (and at alpha 1.4e-3, theta_e 0.66,
# k_ev 1.23e-10, rtol 1e-4: INVARIANT_BROKEN after 757).
_QUASI_STATIC = {"theta_0": 0.3, "theta_e": 0.66, "theta_r": 0.0, "k_ev": 1.2e-10}


def test_a_stiff_line_on_its_quasi_static_line_sticks_without_chattering():
    run = run_kernel(Scene(alpha=1.4e-3, **_QUASI_STATIC), Numerics(rtol=1e-8, atol=1e-12))
    assert run.events == 1 and run.refused_depinnings > 0  # the first pinning, then stick to the end
    # reference: the same line with the stick friction throughout (the constant law, which
    # never switches), at rtol 1e-12; the chattering run of before at rtol 1e-12 agreed
    # with it within 2.9e-6 in ln R beyond ln V = -20. The slip friction throughout, the
    # wrong state, is 1.0e-4 away there (where the line is no longer stiff); measured 2.6e-6
    tight = Numerics(rtol=1e-12, atol=1e-14)
    stick = run_kernel(Scene(alpha=1.4e-3, friction="constant", **_QUASI_STATIC), tight)
    slip = run_kernel(Scene(alpha=0.0, friction="constant", **_QUASI_STATIC), tight)

    def late_gap(other):
        late = other.table[:, 0] > 20.0
        reference = np.interp(other.table[late, 0], stick.table[:, 0], stick.log_radius)
        return np.max(np.abs(other.log_radius[late] - reference))

    assert late_gap(run) < 2e-5 < late_gap(slip)
    assert run.drying_time == pytest.approx(stick.drying_time, rel=1e-9)


def test_a_stick_rate_depinning_off_the_quasi_static_line_is_kept():
    # the 14 stick phases of k_ev = 1e-7, alpha = 100 end by the stick rate in Rodas4 steps
    # off any quasi-static line: none is refused
    run = run_kernel(Scene(alpha=100.0, k_ev=1e-7))
    assert run.refused_depinnings == 0 and run.stiff_steps > 0 and len(run.stick_phases()[0]) == 14


# theta_R within 12 to 19 rtol of theta_e (rtol 1e-4): after the last depinning the stiff
# slip falls below theta_R and cannot pin again; DOP853 at its stability boundary there
# oscillated by 5e-3 in ln theta and rose above theta_e by 1.4e-3 to 3.0e-3
# (INVARIANT_BROKEN); Rodas4 at once (`_machine.slip_is_narrow`) keeps it below
NARROW_SLIPS = (
    Scene(theta_0=0.18, theta_e=0.41, theta_r=0.4095, k_ev=6.4e-8, alpha=0.017),
    Scene(theta_0=0.82, theta_e=0.82, theta_r=0.8187, k_ev=1.5e-6, alpha=1.5e-4),
    Scene(theta_0=0.3, theta_e=0.78, theta_r=0.7785, k_ev=2.8e-10, alpha=6e-3),
)


@pytest.mark.parametrize("scene", NARROW_SLIPS, ids=lambda s: f"theta_r={s.theta_r}")
def test_a_stiff_slip_just_below_theta_e_keeps_the_angle_below_it(scene):
    run = run_kernel(scene, Numerics(rtol=1e-4, atol=1e-12, throw=False))
    assert run.outcome.succeeded and invariant_error(scene, run.table) < 1e-4, run.message()
    # measured 4.5e-7 to 6.1e-7 against rtol 1e-12
    assert run.drying_time == pytest.approx(run_kernel(scene, Numerics(rtol=1e-12, atol=1e-14)).drying_time, rel=2e-6)
    assert _kernel.slip_is_narrow(kernel_inputs(scene, Numerics(rtol=1e-4))[0], 1e-4)
    assert not _kernel.slip_is_narrow(kernel_inputs(scene, Numerics())[0], 1e-10)
