"""Property-based checks (hypothesis): the valid domain of the reduced model and its bad input.

The default budget keeps the suite fast; the tests marked slow draw many more cases.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reduced
from reduced import Outcome, Scene, ring_table, run_summary, simulate, theory


@st.composite
def scenes(draw):
    """Any valid scene of the model: angles, evaporation, friction over their whole ranges."""
    theta_e = draw(st.floats(0.02, 0.95))
    theta_0 = theta_e * draw(st.floats(0.2, 1.0))
    theta_r = theta_e * draw(st.floats(0.0, 1.0))
    k_ev = 10 ** draw(st.floats(-6.0, -0.5))
    C = draw(st.floats(1.0, 20.0))
    alpha = draw(st.one_of(st.just(math.inf), st.floats(0.0, 1e4)))
    friction = draw(st.sampled_from(["two-state", "constant"]))
    if friction == "constant" and math.isinf(alpha):
        alpha = 100.0
    return Scene(theta_0=theta_0, theta_e=theta_e, theta_r=theta_r, k_ev=k_ev, C=C, alpha=alpha, friction=friction)


def check_invariants(scene: Scene):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        ds = simulate(scene, throw=False)
        again = simulate(scene, throw=False)
    outcome = Outcome(ds.attrs["outcome"])  # a documented outcome, whatever happened
    assert ds.attrs["outcome_name"] == outcome.label
    for name in ("contact_radius", "contact_angle", "volume", "time"):
        assert np.all(np.isfinite(ds[name].values)), name
    assert ds.identical(again)  # determinism
    if not outcome.succeeded:
        return
    radius = ds.contact_radius.values
    assert np.all((radius > 0) & (radius <= 1.0))
    assert np.all(np.diff(np.log(radius)) <= 0.0)
    assert np.all(ds.contact_angle.values <= scene.theta_e * (1 + 1e-12))
    # V never grows, to its round-off (1e-14 relative): the rows of one switch, at one time, differ
    # in the last bits (1.3e-18, 6 ulp, at V = 1.7e-3, theta_R = 0.906 theta_e)
    volume = ds.volume.values
    assert np.all(np.diff(volume) <= 1e-14 * volume[:-1])
    rings = ring_table(ds)
    assert np.all(np.diff(rings.radius_pin.values) < 0)  # rings shrink inwards
    assert int(rings.ring_count) <= int(rings.stick_phase_count)
    mu = reduced.deposit_profile(ds, np.linspace(0.0, 1.0, 201))
    area = np.pi * np.diff(np.linspace(0.0, 1.0, 201) ** 2)
    assert mu.values.min() >= -1e-9 * mu.values.max()
    assert float((mu.values * area).sum()) == pytest.approx(1.0, abs=1e-9)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_the_valid_domain_keeps_its_invariants(scene):
    check_invariants(scene)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_the_valid_domain_keeps_its_invariants_many_cases(scene):
    check_invariants(scene)


@st.composite
def slow_drying_runs(draw):
    """A valid scene down to k_ev = 1e-10, with the ends of alpha (0, inf) and of theta_R (0, theta_e), and an rtol.

    theta_R covers [0, theta_e], with the band above 0.99 theta_e drawn on its own: there
    the ring spacing of Eq. 15, r (1 - (theta_R/theta_e)^(1/3)), falls below 0.3 % of r;
    below `Numerics.cycle_resolution` (0.1 %, theta_R above 0.997 theta_e) the cycles
    are averaged after the first (without, a pinning line went through more than
    `Numerics.max_events` stick-slip cycles: 6.5e4 at theta_R = 0.999 theta_e, k_ev =
    1e-10, alpha = inf, and 2e5 steps at 0.9999). Just below that band a run whose
    cycles would exceed `Numerics.max_events` averages the ones beyond the limit the same
    way (theta_R = 0.99648 theta_e, k_ev = 1e-10: 20,819 events resolved, MAX_EVENTS
    before). The rtol is the default or looser:
    1e-6, and 1e-4 or 1e-2 (the loosest `reduced.Numerics` allows; a run that breaks the
    invariants there is integrated again tighter) where alpha is 0 or at least 1e-2 (alpha
    below 0.04 at rtol 1e-4 is drawn by `small_alpha_runs`).
    """
    theta_e = draw(st.floats(0.02, 0.95))
    theta_0 = theta_e * draw(st.one_of(st.just(1.0), st.floats(0.2, 1.0)))
    theta_r = theta_e * draw(st.one_of(st.sampled_from([0.0, 1.0]), st.floats(0.0, 0.99), st.floats(0.99, 1.0)))
    k_ev = 10 ** draw(st.floats(-10.0, -0.5))
    alpha = draw(st.one_of(st.sampled_from([0.0, math.inf]), st.floats(1e-4, 1e5)))
    rtols = [1e-10, 1e-6] + ([1e-4, 1e-2] if alpha == 0.0 or alpha >= 1e-2 else [])
    scene = Scene(theta_0=theta_0, theta_e=theta_e, theta_r=min(theta_r, theta_e), k_ev=k_ev, alpha=alpha)
    return scene, draw(st.sampled_from(rtols))


@st.composite
def small_alpha_runs(draw):
    """A scene of `slow_drying_runs` with alpha in [1e-4, 0.04], and an rtol up to 1e-2.

    Stick and slip friction nearly equal: a stiff line lies on its quasi-static line, within
    its own error of the stick rate's zero. Before the quasi-static test of a depinning
    (`reduced.kernel`), 8 of 400 such random scenes (rtol 1e-4) switched 580 to 880 times,
    nearly every step, one chattering into INVARIANT_BROKEN; 3 more broke the invariants in
    a stiff slip just below theta_e. With it, at most 28 switches.
    """
    scene, _rtol = draw(slow_drying_runs())
    alpha = 10 ** draw(st.floats(-4.0, math.log10(0.04)))
    return scene.replace(alpha=alpha), draw(st.sampled_from([1e-10, 1e-6, 1e-4, 1e-2]))


def check_completes(scene: Scene, rtol: float):
    numerics = reduced.Numerics(rtol=rtol, atol=min(1e-12, rtol * 1e-2), throw=False)
    run = reduced.run_kernel(scene, numerics)
    assert run.outcome.succeeded, (scene, rtol, run.message())
    assert ("averaged from" in run.message()) == (not math.isnan(run.averaged_radius))
    # most steps: a scene just below the averaging band runs its 20,000 switching events first
    # (117,829 steps at theta_R = 0.9961 theta_e, k_ev = 1e-10), then is averaged at the limit
    assert run.steps < 160_000, (scene, rtol, run.steps)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slow_drying_runs())
def test_every_slowly_drying_scene_completes(run):
    check_completes(*run)


def check_completes_without_chattering(scene: Scene, rtol: float):
    check_completes(scene, rtol)
    run = reduced.run_kernel(scene, reduced.Numerics(rtol=rtol, atol=min(1e-12, rtol * 1e-2)))
    assert run.events < 300, (scene, rtol, run.events)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_alpha_runs())
def test_small_alpha_completes_without_chattering(run):
    check_completes_without_chattering(*run)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_alpha_runs())
def test_small_alpha_completes_without_chattering_many_cases(run):
    check_completes_without_chattering(*run)


@pytest.mark.slow
@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slow_drying_runs())
def test_every_slowly_drying_scene_completes_many_cases(run):
    check_completes(*run)


FIELDS = ("theta_0", "theta_e", "theta_r", "k_ev", "C", "alpha")
bad_numbers = st.one_of(
    st.just(math.nan),
    st.just(-math.inf),
    st.floats(-1e300, -1e-300),
    st.floats(1.0, 1e300),
    st.sampled_from([True, None, "0.3", 1j, [0.2], np.array([0.1, 0.2])]),
)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(FIELDS), bad_numbers)
def test_bad_scene_values_name_the_field(field, value):
    # a value outside a field's range (or not a number) is a ValueError naming the field;
    # large values are in range for k_ev, C and alpha, and then the scene is valid
    try:
        Scene(**{field: value})
    except ValueError as exc:
        assert f"{field}=" in str(exc)
    else:
        assert field in ("k_ev", "C", "alpha") and isinstance(value, float) and value >= 1.0


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["rtol", "atol", "max_step", "solute_tol", "max_steps", "max_events"]),
    st.one_of(st.just(math.nan), st.floats(-1e300, 0.0), st.floats(1e10, 1e300), st.sampled_from([True, "1"])),
)
def test_bad_numerics_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"{field}="):
        reduced.Numerics(**{field: value})


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(-1.0)), min_size=0, max_size=5))
def test_bad_profile_edges_are_refused_by_name(edges):
    ds = _paper_run()
    clean = np.asarray(edges, dtype=float)
    valid = clean.size >= 2 and np.all(np.isfinite(clean)) and clean.min() >= 0 and np.all(np.diff(clean) > 0)
    valid = valid and clean.max() <= 1e6
    if valid:
        mu = reduced.deposit_profile(ds, clean)
        assert np.all(np.isfinite(mu.values))
    else:
        with pytest.raises(ValueError, match="edges"):
            reduced.deposit_profile(ds, clean)


_CACHE: dict = {}


def _paper_run():
    if "ds" not in _CACHE:
        _CACHE["ds"] = simulate(Scene())
    return _CACHE["ds"]


def test_run_summary_agrees_with_the_ring_table_on_random_scenes():
    rng = np.random.default_rng(7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        for _ in range(10):
            theta_e = rng.uniform(0.1, 0.8)
            scene = Scene(
                theta_0=theta_e, theta_e=theta_e, theta_r=rng.uniform(0, theta_e), k_ev=10 ** rng.uniform(-5, -1)
            )
            summary = run_summary(scene)
            rings = ring_table(simulate(scene, throw=False))
            assert summary["ring_count"] == int(rings.ring_count)
            np.testing.assert_array_equal(summary["radius_pin"], rings.radius_pin.values)
