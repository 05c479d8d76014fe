"""fit_rings: from ring radii back to theta_R and C k_ev, with honest intervals.

The truths are scenes run through the model itself (`reduced.fit.model_rings`, the
quantity the fit compares with); noise is drawn by the tests.
"""

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import reduced
import reduced.fit
from reduced import Numerics, Scene, fit_rings
from reduced.fit import DEFAULT_SIGMA, delta_chi2, model_rings
from reduced.fit.inputs import check_radii
from reduced.fit.problem import Parameter, Problem
from reduced.fit.profile import intervals

TRUTH = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=100.0)
PINNED = TRUTH.replace(alpha=math.inf)


def rings_of(scene, n, position="centroid"):
    positions, count, _, _, usable = model_rings(scene, Numerics(), n, position)
    assert usable and count >= n
    return positions


def interval(fit, name):
    return fit["lower"].sel(parameter=name).item(), fit["upper"].sel(parameter=name).item()


def estimate(fit, name):
    return fit["estimate"].sel(parameter=name).item()


def test_exact_rings_give_back_the_scene_with_intervals_around_it():
    fit = fit_rings(rings_of(TRUTH, 5), theta_e=0.4, sigma=3e-3, alpha=100.0)
    assert estimate(fit, "theta_r") == pytest.approx(0.2, abs=1e-5)
    assert estimate(fit, "c_k_ev") == pytest.approx(0.01, rel=1e-4)
    assert estimate(fit, "k_ev") == pytest.approx(1e-3, rel=1e-4)  # C = 10 assumed
    low, high = interval(fit, "theta_r")
    # 5 rings to 0.3 % of R0 pin theta_R to a few per cent (the identifiability map's number)
    assert 0.19 < low < 0.2 < high < 0.21
    low, high = interval(fit, "c_k_ev")
    assert 0.008 < low < 0.01 < high < 0.0125
    assert fit.attrs["chi2_min"] < 1e-8
    assert fit.attrs["degrees_of_freedom"] == 3
    np.testing.assert_allclose(fit["residual"].values, 0.0, atol=1e-6)
    assert fit.attrs["interval_method"] == "profile likelihood"
    assert 50 < fit.attrs["model_runs"] < 2000


def test_intervals_follow_the_chi2_threshold():
    # a wider level widens the interval as the profile says: the 99 % interval holds the 68 % one
    radii = rings_of(TRUTH, 5) + np.array([2e-3, -1e-3, 3e-3, -2e-3, 1e-3])
    narrow = fit_rings(radii, theta_e=0.4, sigma=3e-3, level=0.68, alpha=100.0)
    wide = fit_rings(radii, theta_e=0.4, sigma=3e-3, level=0.99, alpha=100.0)
    assert narrow.attrs["delta_chi2"] == pytest.approx(0.9889, rel=1e-3)  # chi2.ppf(0.68, 1)
    for name in ("theta_r", "c_k_ev"):
        (a, b), (c, d) = interval(narrow, name), interval(wide, name)
        assert c < a < estimate(narrow, name) < b < d
        # a quadratic profile scales the half-width by sqrt(6.635 / 0.989) = 2.59
        assert (d - c) / (b - a) == pytest.approx(2.59, rel=0.25)


def _coverage(draws, level, seed):
    truth = rings_of(TRUTH, 5)
    rng = np.random.default_rng(seed)
    hits = np.zeros(2)
    for _ in range(draws):
        fit = fit_rings(truth + rng.normal(0.0, 3e-3, truth.size), theta_e=0.4, sigma=3e-3, level=level, alpha=100.0)
        for k, (name, value) in enumerate((("theta_r", 0.2), ("c_k_ev", 0.01))):
            low, high = interval(fit, name)
            hits[k] += low <= value <= high
    return hits / draws


@pytest.mark.slow  # a coverage study: 400 fits, ~2 minutes of CPU
def test_intervals_cover_the_truth_at_their_nominal_rate_over_many_draws():
    # 200 noisy ring sets at each level; at 68 % both too narrow and too wide intervals fail:
    # the binomial standard error is 3.3 %, and 3 of them bound the accepted range. Intervals from
    # the 95 % threshold (3.84) would cover ~95 % at the 68 % level; a Wald interval or a wrong
    # sigma would miss too.
    for level, draws in ((0.68, 200), (0.95, 200)):
        coverage = _coverage(draws, level, seed=5)
        np.testing.assert_array_less(np.abs(coverage - level), 3 * math.sqrt(level * (1 - level) / draws))


def test_rings_determine_c_times_k_ev_and_not_each():
    radii = rings_of(TRUTH, 5)
    # C = 2, k_ev = 5e-3 gives the same rings as C = 10, k_ev = 1e-3
    np.testing.assert_allclose(rings_of(TRUTH.replace(C=2.0, k_ev=5e-3), 5), radii, rtol=1e-9)
    assumed = fit_rings(radii, theta_e=0.4, sigma=3e-3, alpha=100.0)
    with_c = fit_rings(radii, theta_e=0.4, sigma=3e-3, C=2.0, alpha=100.0)
    with_k = fit_rings(radii, theta_e=0.4, sigma=3e-3, k_ev=5e-3, alpha=100.0)
    assert estimate(with_c, "c_k_ev") == pytest.approx(estimate(assumed, "c_k_ev"), rel=1e-6)
    assert estimate(with_c, "k_ev") == pytest.approx(5e-3, rel=1e-4)
    assert estimate(with_k, "C") == pytest.approx(2.0, rel=1e-4)
    assert interval(with_k, "C")[0] == pytest.approx(interval(assumed, "c_k_ev")[0] / 5e-3, rel=1e-4)
    assert "C = 10 (the paper gives none)" in assumed.attrs["identifiability"]
    assert assumed.attrs["C_source"].startswith("assumed")
    assert with_k.attrs["scene_k_ev"] == 5e-3 and with_k.attrs["scene_C"] == pytest.approx(2.0, rel=1e-4)
    with pytest.raises(ValueError, match="only their product"):
        fit_rings(radii, theta_e=0.4, C=2.0, k_ev=5e-3)


def test_rings_missing_at_the_inside_are_fitted_to_the_outermost_model_rings():
    radii = rings_of(TRUTH, 4)  # the model has 8 stick phases; the inner 4 unseen
    fit = fit_rings(radii, theta_e=0.4, sigma=2e-3, alpha=100.0)
    low, high = interval(fit, "theta_r")
    assert low <= 0.2 <= high
    assert "the 4 measured are its outermost, the inner 4 are taken as unresolved" in fit.attrs["identifiability"]
    assert fit.sizes["model_ring"] == 8 and fit.sizes["ring"] == 4


def test_a_resolution_makes_unseen_rings_count():
    radii = rings_of(PINNED, 7)  # spacings 0.27 ... 0.072; the 8th ring is 0.020 inside the 7th
    free = fit_rings(radii[:5], theta_e=0.4, sigma=2e-3, alpha="pinned")
    # seen down to 0.02 R0 spacing: all 7 must be the visible ones, so 5 alone contradict the truth
    strict = fit_rings(radii[:5], theta_e=0.4, sigma=2e-3, alpha="pinned", resolution=0.03)
    assert free.attrs["chi2_min"] < 1e-8
    assert strict.attrs["chi2_min"] > 5.0
    # with all seven the truth is consistent again: the 8th ring is spaced below the resolution
    seven = fit_rings(radii, theta_e=0.4, sigma=2e-3, alpha="pinned", resolution=0.03)
    assert seven.attrs["chi2_min"] < 1e-6
    assert estimate(seven, "theta_r") == pytest.approx(0.2, abs=1e-4)


def test_alpha_fitted_says_whether_the_line_was_pinned():
    with pytest.warns(reduced.fit.AlphaUndeterminedWarning, match="alpha >= "):
        pinned = fit_rings(rings_of(PINNED, 6), theta_e=0.4, sigma=2e-3, alpha="fit")
    assert int(pinned["upper_open"].sel(parameter="alpha")) == 1  # only a lower bound
    assert pinned.attrs["pinned_delta_chi2"] < 1e-6
    assert "consistent with a pinned line" in pinned.attrs["identifiability"]
    creeping = fit_rings(rings_of(TRUTH.replace(alpha=30.0), 6), theta_e=0.4, sigma=2e-3, alpha="fit")
    low, high = interval(creeping, "alpha")
    assert low < 30.0 < high < 60.0
    assert creeping.attrs["pinned_delta_chi2"] > 50.0
    assert "the line was not pinned" in creeping.attrs["identifiability"]


def test_radii_in_si_units_with_r0_given_or_fitted():
    radii = rings_of(TRUTH, 5)
    in_r0 = fit_rings(radii, theta_e=0.4, sigma=3e-3, alpha=100.0)
    in_m = fit_rings(radii * 1.5e-3, theta_e=0.4, sigma=3e-3 * 1.5e-3, R0=1.5e-3, units="m", alpha=100.0)
    assert estimate(in_m, "theta_r") == pytest.approx(estimate(in_r0, "theta_r"), abs=1e-7)
    assert interval(in_m, "theta_r") == pytest.approx(interval(in_r0, "theta_r"), abs=1e-6)
    assert float(in_m["R0"]) == 1.5e-3 and in_m["R0"].attrs["units"] == "m"
    # R0 unknown: estimated from the rings; one parameter more, so wider intervals
    unknown = fit_rings(radii * 1.5e-3, theta_e=0.4, sigma=3e-3 * 1.5e-3, R0="fit", alpha=100.0)
    assert float(unknown["R0"]) == pytest.approx(1.5e-3, rel=1e-5)
    assert estimate(unknown, "theta_r") == pytest.approx(0.2, abs=1e-4)
    low, high = interval(unknown, "theta_r")
    assert high - low > interval(in_r0, "theta_r")[1] - interval(in_r0, "theta_r")[0]
    assert unknown.attrs["degrees_of_freedom"] == 2


@pytest.mark.parametrize(
    ("radii", "kwargs", "match"),
    [
        ([1.0, 0.5, 0.6], {}, "must decrease strictly"),
        ([1.0, 0.7, 0.7], {}, "must decrease strictly"),
        ([1.0, 0.9, 0.5], {}, "spacing grows inwards"),
        ([1.0, 0.8, 0.5, 0.1], {"sigma": 1e-3}, "spacing grows inwards"),
        ([1.2, 1.1, 1.0], {}, "2 rings lie outside R0"),
        ([1.0], {}, "at least 2"),
        ([1.0, float("nan")], {}, "finite"),
        ([1.0, 0.7, 0.5], {"sigma": [0.01, 0.01]}, "2 values for 3 radii"),
        ([1.0, 0.7, 0.5], {"sigma": 0.0}, "sigma must be finite and > 0"),
        ([1.0, 0.7, 0.5], {"alpha": "sometimes"}, "alpha="),
        ([1.0, 0.7, 0.5], {"level": 1.0}, "level=1"),
        ([1.0, 0.7, 0.5], {"theta_0": 0.5}, "theta_0=0.5"),
    ],
)
def test_sets_the_model_cannot_produce_are_refused(radii, kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_rings(radii, theta_e=0.4, **kwargs)


def test_noise_within_three_sigma_is_fitted_not_refused():
    # spacings that grow inwards by less than the noise allows are a noisy model set, not an error
    radii = rings_of(TRUTH, 5)
    radii[2] += 0.004  # 0.8 sigma: moves one spacing by 0.008 against a 3-sigma allowance of 0.037
    fit = fit_rings(radii, theta_e=0.4, sigma=0.005, alpha=100.0)
    low, high = interval(fit, "theta_r")
    assert low <= 0.2 <= high and high - low < 0.05  # the truth, to a tenth of theta_e
    assert fit.attrs["goodness_of_fit_p"] > 0.05  # chi2 = 0.39 for 3 degrees of freedom
    assert "consistent with sigma" in fit.attrs["identifiability"]


@pytest.mark.parametrize(("factor", "refused"), [(0.97, False), (1.03, True)])
def test_spacing_growth_is_refused_beyond_three_sigma_of_its_noise(factor, refused):
    # the growth 2 r_1 - r_0 - r_2 of three rings with equal sigma has standard deviation
    # sqrt(1 + 4 + 1) sigma: the allowance is 3 sqrt(6) sigma, within 3 % either side
    sigma = np.full(5, 0.005)
    radii = rings_of(TRUTH, 5)
    growth = 2.0 * radii[2] - radii[1] - radii[3]  # negative: the model's spacings shrink inwards
    radii[2] += 0.5 * (factor * 3.0 * math.sqrt(6.0) * 0.005 - growth)
    if refused:
        with pytest.raises(ValueError, match=r"radii\[1\]-radii\[2\]=.* < radii\[2\]-radii\[3\]"):
            check_radii(radii, sigma, r0_known=True)
    else:
        check_radii(radii, sigma, r0_known=True)


def test_the_result_is_a_netcdf_safe_dataset_with_provenance(tmp_path):
    fit = fit_rings(rings_of(TRUTH, 4), theta_e=0.4, surface=9, alpha=100.0)
    assert fit.attrs["sigma_source"].startswith("assumed")
    assert fit["sigma"].values[0] == DEFAULT_SIGMA
    for key, value in fit.attrs.items():
        assert value is not None and not isinstance(value, (bool, dict)), key
    assert fit.attrs["model"] == "reduced" and fit.attrs["multiring_version"]
    assert fit.attrs["scene_theta_r"] == pytest.approx(estimate(fit, "theta_r"))
    assert reduced.Outcome(fit.attrs["outcome"]).succeeded
    assert fit["chi2_surface"].shape == (9, 9)
    # the surface's minimum is no lower than the fit's (the fit found the minimum)
    assert fit["chi2_surface"].min() >= fit.attrs["chi2_min"] - 1e-9
    fit.to_netcdf(tmp_path / "fit.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "fit.nc", engine="h5netcdf")
    assert back.attrs["identifiability"] == fit.attrs["identifiability"]
    np.testing.assert_array_equal(back["estimate"].values, fit["estimate"].values)
    back.close()


def test_the_fit_figure_is_drawn(tmp_path, drawn):
    from reduced.plotting import plot_fit

    fit = fit_rings(rings_of(TRUTH, 5), theta_e=0.4, sigma=3e-3, surface=15, alpha=100.0)
    plot_fit(fit, tmp_path / "fit.png")
    drawn(tmp_path / "fit.png", min_pixels=(900, 700))


@pytest.mark.parametrize("alpha", [30.0, math.inf])
def test_the_centroid_is_the_mean_radius_of_the_solute_of_the_stick_phase(alpha):
    # reference: the mean radius r dF / dF of the deposit between depinning and pinning radius,
    # a midpoint sum over 4001 points of reduced.cumulative_deposit; the 8-point Gauss rule of
    # model_rings is within 5.4e-5 of each ring's width (the pinning radius is 0.3-0.6 widths off)
    scene = TRUTH.replace(alpha=alpha)
    run = reduced.simulate(scene)
    table = reduced.ring_table(run)
    centroid = rings_of(scene, 5)
    for k in range(5):
        low, high = float(table["radius_depin"][k]), float(table["radius_pin"][k])
        if alpha == math.inf:  # a pinned line lays its ring at the pinning radius
            assert centroid[k] == high
            continue
        r = np.linspace(low, high, 4001)
        fraction = reduced.cumulative_deposit(run, r)
        mean = float(0.5 * (r[1:] + r[:-1]) @ np.diff(fraction)) / (fraction[-1] - fraction[0])
        assert abs(centroid[k] - mean) < 1e-4 * (high - low), k


def test_an_unknown_r0_is_the_weighted_least_squares_scale():
    # R0 profiled in closed form: the s minimising sum ((r - s m) / sigma)^2 (numpy's lstsq)
    model = np.array([1.0, 0.71, 0.5, 0.33])
    sigma = np.array([0.01, 0.02, 0.01, 0.03])
    radii = 1.5 * model + np.array([0.004, -0.01, 0.002, 0.02])
    problem = Problem(radii, sigma, TRUTH, Numerics(), "centroid", True, None, [], k_ev_given=False)
    expected = np.linalg.lstsq((model / sigma)[:, None], radii / sigma, rcond=None)[0][0]
    assert problem.scale(model) == pytest.approx(expected, rel=1e-12)
    known = Problem(radii, sigma, TRUTH, Numerics(), "centroid", False, None, [], k_ev_given=False)
    assert known.scale(model) == 1.0


class _LinearProblem:
    """chi2 = |A x - b|^2: quadratic, so a profile interval is x_j +- sqrt(delta (A^T A)^-1_jj) exactly."""

    A = np.array([[1.0, 0.5], [0.3, 2.0], [1.0, 1.0], [0.2, -1.0]])
    b = np.array([1.0, 2.0, 0.5, -0.3])

    def __init__(self, high=10.0):
        self.parameters = [Parameter(name, "value", -10.0, high, 1.0, "1", name) for name in ("a", "b")]

    def residuals(self, x):
        return self.A @ x - self.b

    def chi2(self, x):
        res = self.residuals(x)
        return float(res @ res)

    def usable(self, x):
        return True


def test_profile_intervals_of_a_quadratic_chi2_are_the_exact_ones():
    problem = _LinearProblem()
    best = np.linalg.lstsq(problem.A, problem.b, rcond=None)[0]
    delta = delta_chi2(0.95)
    assert delta == pytest.approx(1.959964**2, rel=1e-6)  # the 95 % point of a normal, squared
    half = np.sqrt(delta * np.diag(np.linalg.inv(problem.A.T @ problem.A)))
    ends, better, se = intervals(problem, best, problem.chi2(best), delta)
    assert better is None
    np.testing.assert_allclose(se * np.sqrt(delta), half, rtol=1e-6)
    for j, (low, high, low_open, high_open) in enumerate(ends):
        assert not low_open and not high_open
        # the root finder's tolerance is a hundredth of a standard error
        assert abs(low - (best[j] - half[j])) < 1e-2 * se[j]
        assert abs(high - (best[j] + half[j])) < 1e-2 * se[j]


def test_a_profile_open_at_the_search_limit_and_a_better_point_found_on_the_way():
    problem = _LinearProblem()
    best = np.linalg.lstsq(problem.A, problem.b, rcond=None)[0]
    half = math.sqrt(delta_chi2(0.95) * np.linalg.inv(problem.A.T @ problem.A)[0, 0])
    limited = _LinearProblem(high=best[0] + 0.5 * half)  # the threshold lies beyond the search
    ends, better, _ = intervals(limited, best, limited.chi2(best), delta_chi2(0.95))
    assert better is None
    assert ends[0][1] == limited.parameters[0].high and ends[0][3] and not ends[0][2]
    # starting off the minimum, the walk meets a lower chi2 and hands it back
    start = best + np.array([0.3 * half, 0.0])
    ends, better, _ = intervals(problem, start, problem.chi2(start), delta_chi2(0.95))
    assert better is not None and problem.chi2(better) < problem.chi2(start) - 1e-3


# ----------------------------------------------------------------------------- alpha unknown
ISSUE_PINNED = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.25, k_ev=2e-3, C=10.0, alpha=math.inf)


def test_the_default_fits_alpha_and_its_intervals_hold_a_pinned_truth():
    # rings of a pinned line with 0.3 % noise: alpha = 100 given would miss the truth (theta_R 0.25,
    # C k_ev 0.02); the default fits alpha, says it is only bounded below, and the intervals profiled
    # over it hold the truth and are wider than those of alpha known
    radii = rings_of(ISSUE_PINNED, 6) + np.random.default_rng(0).normal(0.0, 3e-3, 6)
    with pytest.warns(reduced.fit.AlphaUndeterminedWarning, match="do not determine alpha"):
        fit = fit_rings(radii, theta_e=0.4, sigma=3e-3)
    assert fit.attrs["alpha_setting"] == "fit" and fit.attrs["alpha_determined"] == "lower bound only"
    assert int(fit["upper_open"].sel(parameter="alpha")) == 1
    assert "The rings do not determine alpha" in fit.attrs["identifiability"]
    known = fit_rings(radii, theta_e=0.4, sigma=3e-3, alpha="pinned")
    assert known.attrs["alpha_determined"] == "given"
    for name, value in (("theta_r", 0.25), ("c_k_ev", 0.02)):
        low, high = interval(fit, name)
        assert low <= value <= high, (name, low, high)
        k_low, k_high = interval(known, name)
        # alpha's uncertainty widens them: they hold the pinned line's, and reach further (measured 25 %)
        assert low <= k_low * (1 + 1e-6) and high >= k_high * (1 - 1e-6)
        assert high - low > 1.15 * (k_high - k_low), (name, low, high, k_low, k_high)
    given = fit_rings(radii, theta_e=0.4, sigma=3e-3, alpha=100.0)
    assert not interval(given, "theta_r")[0] <= 0.25 <= interval(given, "theta_r")[1]  # the wrong assumption


def test_alpha_determined_by_rings_of_a_creeping_line_gives_no_warning():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_rings(rings_of(TRUTH.replace(alpha=30.0), 6), theta_e=0.4, sigma=2e-3)
    assert fit.attrs["alpha_determined"] == "yes"
    low, high = interval(fit, "alpha")
    assert low < 30.0 < high


def test_a_six_ring_fit_with_alpha_unknown_takes_under_two_seconds_of_cpu():
    # CPU time of this process (the machine is shared: wall time would measure the neighbours)
    import time

    radii = rings_of(TRUTH.replace(alpha=300.0), 6) + np.random.default_rng(2).normal(0.0, 3e-3, 6)
    fit_rings(radii[:3], theta_e=0.4, sigma=3e-3, alpha=100.0)  # warm-up: the compiled kernel loaded
    times = []
    for _ in range(2):
        start = time.process_time()
        with pytest.warns(reduced.fit.AlphaUndeterminedWarning):
            fit = fit_rings(radii, theta_e=0.4, sigma=3e-3)
        times.append(time.process_time() - start)
    assert min(times) < 2.0, times
    assert fit.sizes["ring"] == 6


@pytest.mark.slow  # 100 fits with alpha unknown: about 100 s of CPU
def test_intervals_with_alpha_unknown_cover_the_truth_of_100_drops():
    from comparisons.fit_methods import coverage_alpha_unknown

    # theta_R in [0.1, 0.32], C k_ev in [3e-3, 3e-2], alpha from 30 to inf (a quarter pinned), six rings
    # with 0.3 % noise; 95 % intervals: at least 90 % must hold the truth (the binomial standard
    # error of 95 % over 100 draws is 2.2 %: 90 % is 2.3 of them below)
    result = coverage_alpha_unknown(draws=100)
    assert result["theta_r"] >= 0.90 and result["c_k_ev"] >= 0.90, result
    assert result["alpha_undetermined"] > 0  # pinned lines among them: said so
    assert result["refused"] <= 5


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"R0": 5e-324}, ValueError, "R0=5e-324 puts the outermost ring"),
        ({"R0": 1e308}, ValueError, "R0=1e.308 puts the outermost ring"),
        ({"sigma": True}, TypeError, "sigma=True must be a number"),
        ({"sigma": "0.01"}, TypeError, "sigma='0.01' must be a number"),
        ({"sigma": 5e-324}, ValueError, "sigma=5e-324 is .* R0; allowed 1e-09 to 1 R0"),
        ({"sigma": 2.0}, ValueError, "allowed 1e-09 to 1 R0"),
        ({"R0": True}, ValueError, "R0=True must be a number"),
        ({"level": True}, ValueError, "level=True"),
        ({"theta_0": 1e-300}, ValueError, r"theta_0=1e-300 is outside the allowed range \[0.001, 0.4\]"),
        ({"theta_e": 5e-324}, ValueError, "theta_e=5e-324 is outside"),
    ],
)
def test_wild_arguments_are_refused_in_our_words(kwargs, error, match):
    with pytest.raises(error, match=match):
        fit_rings([1.0, 0.72, 0.5, 0.33], **{"theta_e": 0.4, "alpha": 100.0, **kwargs})


def test_radii_that_are_not_numbers_are_refused():
    with pytest.raises(TypeError, match="radii=.* must be a number or an array of numbers"):
        fit_rings([True, False], theta_e=0.4)
    with pytest.raises(TypeError, match="radii="):
        fit_rings(["1", "0.5"], theta_e=0.4)


def test_r0_fitted_for_radii_of_any_magnitude():
    # the working unit is the outermost ring: radii in metres or in light years fit alike
    radii = rings_of(TRUTH, 4)
    for scale in (1e-300, 1e300):
        fit = fit_rings(radii * scale, theta_e=0.4, sigma=3e-3 * scale, R0="fit", alpha=100.0)
        assert estimate(fit, "theta_r") == pytest.approx(0.2, abs=1e-4)
        assert float(fit["R0"]) == pytest.approx(scale, rel=1e-5)


@settings(max_examples=60, deadline=None)
@given(
    r0=st.floats(min_value=0.0, max_value=1e308, allow_subnormal=True),
    sigma=st.floats(min_value=0.0, max_value=1e308, allow_subnormal=True),
)
def test_any_r0_and_sigma_are_refused_or_give_finite_residuals(r0, sigma):
    # what the checks let through, the least-squares search can start from (no scipy error)
    from reduced.fit.inputs import check_settings, measure
    from reduced.fit.problem import make_problem

    radii = np.array([1.0, 0.72, 0.5, 0.33]) * 1e-3
    try:
        measured = measure(radii, sigma, r0, "m", None)
    except ValueError as err:
        assert "R0=" in str(err) or "sigma=" in str(err)
        return
    settings_ = check_settings(
        theta_e=0.4, theta_0=None, friction="two-state", ring_position="centroid", level=0.95, surface=0,
        numerics=None, C=None, k_ev=None, alpha=100.0,
    )  # fmt: skip
    problem = make_problem(measured, settings_)
    x0 = np.array([0.1, -2.0])
    assert np.isfinite(problem.residuals(x0)).all()
