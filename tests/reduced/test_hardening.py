"""What "completed" promises: invariants checked, tolerances converged, docs that hold."""

import math
import warnings

import numpy as np
import pytest

import reduced
from reduced import Numerics, Outcome, Scene, run_summary, simulate, theory
from reduced.simulate import invariant_error, kernel_inputs


def _random_scenes(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        theta_e = rng.uniform(0.05, 0.9)
        yield Scene(
            theta_e=theta_e,
            theta_0=theta_e * rng.uniform(0.3, 1.0),
            theta_r=theta_e * rng.uniform(0.0, 1.0),
            k_ev=10 ** rng.uniform(-7, -1),
            alpha=10 ** rng.uniform(-1, 4),
        )


def test_a_loose_tolerance_keeps_the_invariants():
    # at rtol = 1e-2, before stiff DOP853 steps were held inside their stability region, 25
    # of 400 such scenes let the line advance or the angle exceed theta_e; a run that does
    # is integrated again with tighter tolerances, so none ends as INVARIANT_BROKEN
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        for scene in _random_scenes(60, seed=1):
            run = reduced.run_kernel(scene, Numerics(rtol=1e-2, atol=1e-4))
            assert run.outcome.succeeded, (scene, run.message())
            assert invariant_error(scene, run.table) <= 10 * run.info[reduced.kernel.I_RTOL_USED]
    ds = simulate(Scene(), rtol=1e-2, throw=False)
    assert ds.attrs["outcome_name"] in {m.label for m in Outcome}


# late slips of a pinning line at k_ev = 4.6e-8: at rtol 1e-2 a step moved ln R up by 0.21
_BROKEN_AT_LOOSE = Scene(
    theta_0=0.4247201027513601, theta_e=0.7741336752176455, theta_r=0.43534247795626246, k_ev=4.58445186671272e-08,
    alpha=math.inf,
)  # fmt: skip


def test_a_run_that_breaks_the_invariants_is_integrated_again_tighter():
    loose = Numerics(rtol=1e-2, atol=1e-4)
    p, q = kernel_inputs(_BROKEN_AT_LOOSE, loose)
    table, info = reduced.kernel.integrate(p, q)
    assert invariant_error(_BROKEN_AT_LOOSE, table) > 0.1  # the run as integrated at rtol 1e-2
    run = reduced.run_kernel(_BROKEN_AT_LOOSE, loose)
    assert run.outcome is Outcome.COMPLETED
    assert run.info[reduced.kernel.I_RETRIES] == 1 and run.info[reduced.kernel.I_RTOL_USED] == pytest.approx(1e-3)
    tight = reduced.run_kernel(_BROKEN_AT_LOOSE, Numerics(rtol=1e-2 * 0.1, atol=1e-4 * 0.1))
    np.testing.assert_array_equal(run.table, tight.table)  # the same run as asked for at rtol 1e-3
    assert "integrated again with rtol and atol tightened 10 times (rtol=0.001)" in run.message()
    ds = simulate(_BROKEN_AT_LOOSE, loose)
    assert ds.attrs["rtol_used"] == pytest.approx(1e-3) and ds.attrs["tolerance_retries"] == 1
    assert ds.attrs["outcome_message"] == run.message()


def test_the_invariant_check_marks_a_broken_run():
    table, info = reduced.run_kernel(Scene())
    log_theta = math.log(Scene().theta_0), math.log(Scene().theta_e)
    for column, shift in ((reduced.kernel.COL_RHO, 0.2), (reduced.kernel.COL_SIGMA, -0.2)):
        broken, marked = table.copy(), info.copy()
        broken[len(broken) // 2 :, column] += shift  # the line advances, or the angle rises above theta_e
        reduced.kernel.check_invariants(broken, marked, *log_theta, 1e-3)
        assert Outcome(int(marked[reduced.kernel.I_OUTCOME])) is Outcome.INVARIANT_BROKEN
    kept = info.copy()
    reduced.kernel.check_invariants(table, kept, *log_theta, 1e-10)
    assert Outcome(int(kept[reduced.kernel.I_OUTCOME])) is Outcome.COMPLETED


def test_default_tolerances_keep_every_invariant():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        succeeded = 0
        for scene in _random_scenes(40, seed=2):
            table, info = reduced.run_kernel(scene)
            if Outcome(int(info[reduced.kernel.I_OUTCOME])).succeeded:  # else a documented failure
                assert invariant_error(scene, table) == 0.0
                succeeded += 1
    assert succeeded >= 30  # most random scenes finish at the default tolerance, so the check is not empty


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_the_default_tolerance_is_converged_at_small_k_ev(alpha):
    # k_ev = 1e-7 with alpha = 100 grazes d theta/dt = 0 in its long, stiff stick phase. Explicit
    # DOP853 steps at their stability limit broke it into spurious stick phases at loose
    # tolerances (4359 / 729 at rtol 1e-4 / 1e-6, measured); the kernel's stiff (Rodas4) steps
    # in a stiff stick phase find the tight run's 14 at every rtol from 1e-4 to 1e-12
    scene = Scene(k_ev=1e-7, alpha=alpha)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        default = run_summary(scene)
        tight = run_summary(scene, Numerics(rtol=1e-12, atol=1e-14))
        loose = [run_summary(scene, Numerics(rtol=rtol, atol=rtol * 1e-2)) for rtol in (1e-4, 1e-6)]
    assert default["stick_phase_count"] == tight["stick_phase_count"]
    assert default["ring_count"] == tight["ring_count"]
    # the pinning radius is where a slipping line's angle peaks, a flat maximum: at this k_ev the
    # radii agree to 6.6e-6 (measured, pinned line; 1e-9 at the paper's k_ev = 1e-3)
    np.testing.assert_allclose(default["radius_pin"], tight["radius_pin"], rtol=1e-5)
    for run in loose:  # no spurious stick phases at loose tolerances either
        assert run["stick_phase_count"] == tight["stick_phase_count"]
        assert run["ring_count"] == tight["ring_count"]


def test_theta_r_zero_never_depins_a_line_that_sticks():
    # the documented behaviour (Scene.theta_r): a truly stuck line never depins at theta_R = 0
    for scene in (Scene(theta_r=0.0, alpha=math.inf, k_ev=1e-6), Scene(theta_r=0.0, k_ev=1e-2)):
        assert not theory.line_creeps(scene)
        assert run_summary(scene)["stick_phase_count"] == 1
    # a creeping line (alpha below the threshold) warns; at theta_R = 0 and this k_ev its angle
    # keeps falling to the end (d theta/dt ~ -1.3e-6), so it creeps inwards without depinning:
    # one stick phase, as scipy's Radau at rtol 1e-10 finds (tests/comparisons/test_comparisons.py)
    creeping = Scene(theta_r=0.0, alpha=0.01, k_ev=1e-6)
    assert theory.line_creeps(creeping)
    with pytest.warns(theory.CreepWarning):
        ds = simulate(creeping)
    assert run_summary(creeping)["stick_phase_count"] == 1
    assert ds["contact_radius"].values[-1] < 0.1  # it crept most of the way in, stuck


@pytest.mark.parametrize(
    "call, error, words",
    [
        (lambda: simulate(Scene(), {"rtol": 1e-6}), TypeError, "numerics="),
        (lambda: run_summary(None), TypeError, "scene=None"),
        (lambda: reduced.ring_table(None), TypeError, "time series"),
        (lambda: reduced.deposit_profile(None, [0, 1]), ValueError, "reduced.simulate"),
        (lambda: reduced.deposit_profile(simulate(Scene()), [0, 1j]), ValueError, "real radii"),
        (lambda: reduced.deposit_profile(simulate(Scene()), [0, -1]), ValueError, "edges must be finite"),
    ],
)
def test_bad_arguments_raise_the_right_kind(call, error, words):
    with pytest.raises(error, match=words):
        call()


@pytest.mark.parametrize("option", ["workers", "batch_size", "max_rings"])
@pytest.mark.parametrize("value", [math.inf, math.nan, 2.5, True, "2"])
def test_sweep_options_name_the_field(option, value):
    with pytest.raises(ValueError, match=f"{option}="):
        reduced.sweep(Scene(), k_ev=[1e-3], progress=False, **{option: value})


def test_sweep_axes_refuse_booleans():
    with pytest.raises(ValueError, match="alpha=.*must hold numbers"):
        reduced.sweep(Scene(), alpha=[True, False], progress=False)
