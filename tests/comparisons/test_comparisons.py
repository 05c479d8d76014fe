"""The numbers the validation report states, asserted through the same code paths."""

import json
import math

import numpy as np
import pytest

import reduced
from comparisons import compiled_peer, predict, reduced_methods
from comparisons.cli import main
from comparisons.scipy_baseline import solve_ivp_rings
from reduced import Scene, theory


@pytest.mark.slow  # a work-precision comparison: 6 s
def test_our_integrator_is_left_of_every_scipy_method_below_1e_6():
    wp = reduced_methods.work_precision(
        our_rtols=[1e-8, 1e-10, 1e-12], scipy_rtols=[1e-8, 1e-9, 1e-10], repeats=2, timeout=20.0, peer=False
    )
    assert reduced_methods.PEER not in wp.method.values and wp.attrs["peer"] == "not asked for"
    ours = wp.method.values == reduced_methods.OURS
    accurate = wp.error.values <= 1e-6
    assert np.all(accurate[ours])  # every tolerance of ours reaches 1e-6
    slowest_ours = wp.wall_time.values[ours & accurate].max()
    fastest_scipy = wp.wall_time.values[~ours & accurate].min()
    assert slowest_ours < fastest_scipy / 10
    # and scipy's methods do converge to the same reference (the error is real, not a mismatch)
    for method in reduced_methods.SCIPY_METHODS:
        assert wp.error.values[wp.method.values == method].min() < 1e-5


def test_the_compiled_peer_joins_the_work_precision_chart_where_installed(monkeypatch):
    if compiled_peer.available():
        wp = reduced_methods.work_precision(our_rtols=[1e-6, 1e-10], methods=(), repeats=2)
        peer = wp.method.values == reduced_methods.PEER
        assert peer.sum() == 2 and wp.attrs["peer"] == "included"
        # the same transformed equations converge to the same rings
        assert wp.error.values[peer].min() < 1e-8
    monkeypatch.setattr(compiled_peer, "available", lambda: False)
    wp = reduced_methods.work_precision(our_rtols=[1e-6], methods=(), repeats=2)
    assert reduced_methods.PEER not in wp.method.values
    assert "bench" in wp.attrs["peer"]  # says how to install it


def test_a_creeping_line_at_theta_r_zero_never_depins_in_scipys_radau_either():
    # the reduced kernel's answer (tests/reduced/test_hardening.py), from an independent stiff
    # integrator in time: one stick phase, the line stuck to the end
    scene = Scene(theta_r=0.0, alpha=0.01, k_ev=1e-6)
    result = solve_ivp_rings(scene, method="Radau", rtol=1e-10, atol=1e-14, timeout=60)
    assert result["status"] == "completed"
    assert theory.line_creeps(scene)
    ours = reduced.run_summary(scene)
    assert len(result["radius_pin"]) == ours["stick_phase_count"] == 1


def test_alpha_threshold_of_eq_16():
    study = reduced_methods.alpha_threshold_study()
    alpha_star = study.attrs["alpha_threshold_eq16"]
    # simulated threshold (the first ring creeps past one Eq. 15 spacing) is alpha* to within 2x
    ratio = reduced_methods.simulated_alpha_threshold(study) / alpha_star
    assert 1.0 <= ratio <= 2.0
    # the small-creep estimate from Eq. 16 holds for alpha >> alpha*
    big = study.alpha.values >= 10 * alpha_star
    rel = np.abs(study.first_ring_creep.values[big] / study.creep_estimate.values[big] - 1)
    assert big.sum() >= 5 and rel.max() < 0.12
    # and far below it the first "ring" spreads over most of the drop
    assert study.first_ring_creep.values[0] > 1.0


@pytest.mark.slow  # ~5 s: the quick tier keeps to its 2-minute budget
def test_failure_map_reduced_integrator_survives_where_scipy_fails():
    fmap = reduced_methods.failure_map(k_evs=[1e-8, 1e-3], theta_rs=[0.2], timeout=2.0)
    outcome = fmap.outcome.values  # (method, k_ev, theta_r); ours is the first method
    assert list(fmap.method.values).index(reduced_methods.OURS) == 0
    ok = reduced_methods.Verdict.OK
    assert np.all(outcome[0] == ok)
    assert np.any(outcome[1:, 0] != ok)  # some scipy method fails at k_ev = 1e-8
    assert np.all(outcome[:, 1] == ok)  # all agree at the paper's k_ev


def test_simulated_critical_k_ev_matches_eq_17():
    for alpha, bound in ((math.inf, 1e-5), (100.0, 5e-3)):
        scene = Scene(theta_r=0.2, alpha=alpha)
        k_sim = reduced.phase.simulated_critical_k_ev(scene)
        assert k_sim == pytest.approx(theory.critical_k_ev(scene), rel=bound)


def test_predict_uses_the_cheapest_valid_model():
    p = predict.predict(Scene(), "multiring", 1e-2)
    assert p.model == "Eq. 17" and p.answer is True
    p = predict.predict(Scene(k_ev=0.01, theta_r=0.3), "innermost_ring_radius", 1e-2)
    assert p.model == "Eq. 20"
    assert p.answer == pytest.approx(
        float(reduced.ring_table(reduced.simulate(Scene(k_ev=0.01, theta_r=0.3))).innermost_ring_radius), rel=1e-6
    )
    # Eq. 21 is an estimate: a tight tolerance needs the simulation
    p = predict.predict(Scene(), "innermost_ring_radius", 1e-2)
    assert p.model == "reduced"
    # at the boundary the formula is not trusted
    k_c = theory.critical_k_ev(Scene())
    assert predict.predict(Scene(k_ev=k_c * 1.001), "multiring", 1e-2).model == "reduced"
    with pytest.raises(ValueError, match="question"):
        predict.predict(Scene(), "colour", 1e-2)
    with pytest.raises(ValueError, match="tolerance"):
        predict.predict(Scene(), "multiring", 0.0)


def test_predict_command(capsys, tmp_path):
    argv = ["predict", "--question", "multiring", "--k-ev", "0.01", "--theta-r", "0.3", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "model: Eq. 17" in out and "why:" in out


@pytest.mark.slow
def test_report_has_every_section_and_figure(quick_report, drawn):
    text = quick_report.path.read_text()
    for section in (
        "1. Ring positions",
        "2. The parabolic-profile check",
        "3. Speed against accuracy",
        "4. Where methods fail",
        "5. Model no more than a scene needs",
        "6. From a deposit back to the drop",
        "7. The whole deposit",
        "py-pde",
    ):
        assert section in text
    for png in (
        "rings_overlay.png",
        "validity_map.png",
        "work_precision_reduced.png",
        "failure_map.png",
        "alpha_threshold.png",
        "work_precision_thinfilm.png",
        "work_precision_estimated.png",
        "work_precision_pinned.png",
        "rings_error_bars.png",
        "deposit_distance.png",
    ):
        assert f'src="{png}"' in text
        drawn(quick_report.path.parent / png)


@pytest.mark.slow
def test_report_states_the_numbers_it_computed(quick_report):
    numbers = quick_report.numbers
    alpha_star, alpha_sim = numbers["alpha_threshold"]
    # the Eq. 16 threshold, re-derived: alpha* = (R0 / g(theta_c) - 1) / 4 at k_ev = 1e-5
    scene = Scene(k_ev=1e-5, theta_r=0.2)
    assert alpha_star == pytest.approx((1.0 / float(theory.g(scene, scene.theta_c)) - 1.0) / 4.0, rel=1e-12)
    assert 1.0 <= alpha_sim / alpha_star <= 2.0
    written = json.loads((quick_report.path.parent / "numbers.json").read_text())
    assert written["alpha_threshold"] == [alpha_star, alpha_sim]
    assert f"{alpha_star:.4g}" in quick_report.path.read_text()


@pytest.mark.slow
def test_quick_report_within_its_time_budget(quick_report):
    # CPU seconds, not wall time: the tests beside it share the cores (its wall time was 201 s
    # while two other processes ran, 248 s at a load of 3, for 190 s of CPU)
    assert quick_report.numbers["cpu_seconds"] < 240


def test_models_agree_where_the_validity_map_says_reduced_holds():
    from comparisons import agreement

    # slow evaporation (k_ev <= 1e-3): the film stays within ~4 % of the parabola and the
    # rings land within 2 % of the reduced model's; at k_ev = 1e-2 ring two moves by ~20 %
    table = agreement.comparison_table([Scene(k_ev=1e-3, theta_r=0.24), Scene(k_ev=1e-2, theta_r=0.2)], n_cells=100)
    holds, fails = np.abs(table.relative_difference.values[0, :4]), np.abs(table.relative_difference.values[1, 1])
    assert np.all(holds < 0.02)
    assert table.max_profile_deviation.values[0] < 0.06
    assert fails > 0.05 and table.max_profile_deviation.values[1] > table.max_profile_deviation.values[0]


def test_reduced_deviation_constant_of_predict():
    # predict's validity estimate: a pinned film's deviation from the parabola at V = V0/2 is
    # REDUCED_DEVIATION_PER_K_EV * k_ev (measured 5.7, 6.2, 6.2 at k_ev = 1e-4, 1e-3, 1e-2)
    import thinfilm
    from comparisons.agreement import deviation_at

    for k_ev in (1e-4, 1e-2):
        film = thinfilm.simulate(Scene(k_ev=k_ev, theta_r=0.0, alpha=math.inf), n_cells=100, progress=False)
        assert deviation_at(film, 0.5) / k_ev == pytest.approx(predict.REDUCED_DEVIATION_PER_K_EV, rel=0.15)


@pytest.mark.slow  # 4 thin films to the end of drying at 16 cells, twice: ~10 s
def test_the_film_sections_through_the_engine_equal_the_serial_loop():
    """`deposit_comparison` and the deviation-vs-time curves on 2 workers: the numbers of the films run one by one."""
    import thinfilm
    from comparisons import agreement

    k_evs, theta_rs = [1e-2], [0.1, 0.3]
    table = agreement.deposit_comparison(k_evs, theta_rs, n_cells=16, workers=2)
    for j, theta_r in enumerate(theta_rs):
        red, film, _ = agreement.run_both(Scene(k_ev=k_evs[0], theta_r=theta_r), n_cells=16)
        row = table.isel(k_ev=0, theta_r=j)
        assert (
            int(row.film_outcome) == film.attrs["outcome"] and reduced.contract.Outcome(film.attrs["outcome"]).succeeded
        )
        assert float(row.deposit_distance) == agreement.deposit_distance(red, film)
        assert float(row.dried_in_place) == 1.0 - float(film["deposited_fraction"][-1])
        assert int(row.rings_thinfilm) == int(reduced.ring_table(film)["ring_count"])
        assert int(row.rings_reduced) == int(reduced.ring_table(red)["ring_count"])
        np.testing.assert_array_equal(
            row.cumulative_thinfilm, thinfilm.cumulative_deposit(film, agreement.DEPOSIT_RADII)
        )
    series_k_ev = [1e-2, 3e-3]
    scenes = [Scene(k_ev=k, alpha=math.inf, theta_r=0.0) for k in series_k_ev]
    films = reduced.sweep(scenes=scenes, model=agreement.PinnedSeriesModel(n_cells=16), workers=2, progress=False)
    for i, scene in enumerate(scenes):
        alone = thinfilm.simulate(scene, n_cells=16, progress=False)
        ran = alone.time.size
        assert alone.time.size > 50 and np.isnan(films.series_time.values[i, ran:]).all()
        np.testing.assert_array_equal(films.series_time.values[i, :ran], alone.time.values)
        np.testing.assert_array_equal(films.series_deviation.values[i, :ran], alone.profile_deviation_max.values)
        assert float(films.deviation_at_half_volume[i]) == agreement.deviation_at(alone, 0.5)
        floor = alone.profile_deviation_max.values[alone.time.values >= 0.02].min()
        assert float(films.deviation_floor[i]) == floor
    too_short = reduced.sweep(scenes=scenes[:1], model=agreement.PinnedSeriesModel(n_cells=16, samples=10), workers=1,
                              progress=False)  # fmt: skip
    assert "more than samples=10" in str(too_short.outcome_message.values[0])


@pytest.mark.slow  # 2 scenes at 32 and 16 cells to V = 0.05: ~5 s
def test_the_validity_maps_film_error_is_the_difference_from_the_coarser_film():
    """``ring_film_error``: |film at N - film at N/2 and 4 rtol| / reduced radius of the ring that differs most."""
    import thinfilm
    from comparisons import agreement

    k_evs, theta_rs = [1e-3], [0.1, 0.3]
    vmap = agreement.validity_map(k_evs, theta_rs, n_cells=32, volume_end=0.05, film_error=True, workers=2)
    assert vmap.attrs["film_error_n_cells"] == 16
    for j, theta_r in enumerate(theta_rs):
        scene = Scene(k_ev=k_evs[0], theta_r=theta_r)
        red = reduced.ring_table(reduced.simulate(scene)).radius_pin.values
        fine, coarse = (
            reduced.ring_table(thinfilm.simulate(scene, n_cells=n, rtol=rtol, volume_end=0.05, angle="fit",
                                                 progress=False)).radius_pin.values
            for n, rtol in ((32, 1e-5), (16, 4e-5))
        )  # fmt: skip
        n = min(4, fine.size, red.size)
        assert n >= 2  # a second ring to compare
        ring = 1 + int(np.argmax(np.abs(fine[1:n] / red[1:n] - 1.0)))  # the ring that differs most
        assert float(vmap.ring_difference[0, j]) == abs(fine[ring] / red[ring] - 1.0)
        assert float(vmap.ring_film_error[0, j]) == abs(fine[ring] - coarse[ring]) / red[ring]
        assert 0.0 < float(vmap.ring_film_error[0, j]) < 0.05  # a film error, not a copy of the difference


def test_the_film_error_needs_an_even_number_of_cells_to_halve():
    from comparisons import agreement

    assert agreement.coarser_level(32, {"volume_end": 0.05}) == {"volume_end": 0.05, "n_cells": 16, "rtol": 4e-5}
    assert agreement.coarser_level(50, {"rtol": 1e-6})["rtol"] == 4e-6
    for n_cells in (33, 30):
        with pytest.raises(ValueError, match=f"n_cells={n_cells} must be even and at least 32"):
            agreement.validity_map([1e-3], [0.1], n_cells=n_cells, film_error=True)


@pytest.mark.slow  # one film to the end of drying at 64 and at 32 cells
def test_the_deposits_film_error_is_the_difference_from_the_coarser_film():
    import thinfilm
    from comparisons import agreement

    scene = Scene(k_ev=1e-2, theta_r=0.3)
    table = agreement.deposit_comparison([scene.k_ev], [scene.theta_r], n_cells=64, workers=1, film_error=True)
    red = reduced.simulate(scene)
    fine, coarse = (thinfilm.simulate(scene, n_cells=n, rtol=rtol, angle="fit", progress=False)
                    for n, rtol in ((64, 1e-5), (32, 4e-5)))  # fmt: skip
    r_s = [float(reduced.ring_table(film)["innermost_ring_radius"]) for film in (fine, coarse)]
    row = table.isel(k_ev=0, theta_r=0)
    assert float(row.innermost_ring_film_error) == abs(r_s[0] - r_s[1]) and np.isfinite(r_s).all()
    distances = [agreement.deposit_distance(red, film) for film in (fine, coarse)]
    assert float(row.deposit_distance_film_error) == pytest.approx(abs(distances[0] - distances[1]), rel=1e-12)
    assert 0.0 < float(row.deposit_distance_film_error) < float(row.deposit_distance)
