"""The validation report: each section computed, drawn and written apart; the page they make.

The tests of `compute_*`, `draw_*` and `html_*` run on small Datasets made by hand (no
model run) or on a tiny configuration; those of the page read the quick report
(`quick_report`, about 1.5 minutes) and are marked slow.
"""

import dataclasses
import math
import re

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_rgb

import reduced
from comparisons import agreement, reduced_methods
from comparisons.report import SECTIONS, ReportProgress, ReportSettings, cost, deposits, failures, fit, rings, text
from comparisons.report.profile import cell_edges
from reduced import Scene
from reduced.contract import Outcome
from reduced.plotting import pyplot

Verdict = reduced_methods.Verdict


def _order(page, *needles):
    return [page.index(n) for n in needles]


def _close(fig):
    pyplot().close(fig)


# ----------------------------------------------------------------------------- small hand-made Datasets
def _failures_ds(theta_rs=(0.2,)):
    """A failure map of three methods over four k_ev: RK45 stalls at the two smallest, BDF is wrong at the largest."""
    outcome = np.zeros((3, 4, len(theta_rs)), dtype=np.int8)
    outcome[1, :2, :] = Verdict.STALLED
    outcome[2, 3, :] = Verdict.WRONG
    return xr.Dataset(
        {
            "outcome": (("method", "k_ev", "theta_r"), outcome),
            "euler_stable": (("n_cells", "dt_factor"), np.array([[1, 0], [1, 0]], dtype=np.int8)),
            "largest_rate": ("n_cells", [1.0e4, 1.6e5]),
            "steps_to_dry": ("n_cells", [5.0e3, 8.0e4]),
            "first_ring_creep": ("alpha", [2.0, 0.1, 0.001]),
            "creep_estimate": ("alpha", [1.5, 0.1, 0.001]),
            "alpha_threshold_eq16": ((), 849.5),
            "alpha_threshold_simulated": ((), 1304.0),
            "alpha_100_k_ev": ((), 8.476e-5),
        },
        coords={
            "method": ["ours", "RK45", "BDF"],
            "k_ev": [1e-8, 1e-6, 1e-4, 1e-2],
            "theta_r": list(theta_rs),
            "n_cells": [16, 32],
            "dt_factor": [0.5, 1.5],
            "alpha": [10.0, 1e3, 1e5],
        },
        attrs={"rtol": 1e-8, "timeout_s": 1.0, "ring_spacing_eq15": 0.2, "study_scene_k_ev": 1e-5},
    ).assign_attrs(study_scene_theta_r=0.2)


def _rings_ds(zero=True):
    """Section 1 over two Fig. 3 scenes and three k_ev: rings 2-4 within 0.9 %, 1 % and 22 %."""
    diff = np.array([[0.0, 0.009, -0.005, 0.001], [0.0, 0.01, 0.002, -0.004], [0.0, 0.22, 0.1, 0.05]])
    fig3 = np.array([[0.0, 0.004, 0.002, np.nan], [0.0, -0.003, 0.006, 0.001]])
    ds = xr.Dataset(
        {
            "deposit_reduced": (("theta_r", "radius"), [[1e-3, 1e-2, 10.0], [1e-2, 1.0, 5.0]]),
            "deposit_thinfilm": (("theta_r", "radius"), [[0.1, 0.2, 8.0], [1e-2, 1.1, 4.0]]),
            "ring_difference": (("theta_r", "ring"), fig3),
            "ring_film_error": (("theta_r", "ring"), [[0.0, 0.001, 0.003, np.nan], [0.0, 0.001, 0.001, 0.002]]),
            "dried_in_place": ("theta_r", [0.022, 0.006]),
            "liquid_edge": ("theta_r", [np.nan, 0.5]),
            "line_radius": ("theta_r", [np.nan, 0.8]),
            "film_outcome": ("theta_r", ["dried", "dried"]),
            "series_relative_difference": (("k_ev", "ring"), diff),
            # the film's error: above the difference of k_ev = 1e-4's ring 2 alone, so 8 of 9 exceed it
            "series_film_error": (
                ("k_ev", "ring"),
                np.array([[0, 0.02, 1e-3, 1e-4], [0, 1e-3, 1e-3, 1e-3], [0, 1e-2, 1e-2, 1e-2]]),
            ),  # fmt: skip
            "series_film_outcome": ("k_ev", ["dried", "dried", "dried"]),
            "series_max_profile_deviation": ("k_ev", [0.004, 0.03, 0.2]),
            "series_worst": ("k_ev", np.max(np.abs(diff[:, 1:]), axis=1)),
        },
        coords={"theta_r": [0.0, 0.16], "radius": [0.1, 0.5, 0.9], "ring": [1, 2, 3, 4], "k_ev": [1e-4, 1e-3, 1e-2]},
        attrs={"n_cells": 100, "n_cells_coarse": 50, "angle": "fit", "scene_k_ev": 1e-3, "ring_tolerance": 0.02},
    )
    facts = {"film_inside_half": 0.23, "reduced_inside_half": 3.5e-13, "edge_at_0.1": 0.76, "edge_at_0.01": 0.37}
    facts.update(line_radius=0.952, film_left=0.022, cutoff=1e-3)
    for name, key, _ in rings.ZERO_FACTS if zero else ():
        ds[name] = (), facts[key]
    return ds


def _deposit_table():
    """An `agreement.deposit_comparison` table of 2 k_ev x 3 theta_R, farthest apart at theta_R = 0."""
    shape = (2, 3)
    radius = np.linspace(0.0, 1.0, 5)
    dims = ("k_ev", "theta_r")
    return xr.Dataset(
        {
            "deposit_distance": (dims, [[0.34, 0.01, 0.02], [0.2, np.nan, 0.03]]),
            "innermost_ring_reduced": (dims, np.full(shape, 0.5)),
            "innermost_ring_thinfilm": (dims, np.full(shape, 0.51)),
            "rings_reduced": (dims, np.full(shape, 7)),
            "rings_thinfilm": (dims, np.full(shape, 6)),
            "dried_in_place": (dims, [[0.027, 0.006, 0.01], [0.02, np.nan, 0.0055]]),
            "film_outcome": (dims, np.full(shape, int(Outcome.COMPLETED), dtype=np.int8)),
            "cumulative_reduced": ((*dims, "radius"), np.broadcast_to(radius, (*shape, 5))),
            "cumulative_thinfilm": ((*dims, "radius"), np.broadcast_to(radius**2, (*shape, 5))),
        },
        coords={"k_ev": [1e-3, 1e-2], "theta_r": [0.0, 0.2, 0.4], "radius": radius},
        attrs={"n_cells": 50, "angle": "fit"},
    )


# ----------------------------------------------------------------------------- html from a Dataset
def test_failures_html_states_each_verdict_and_the_thresholds():
    ds = _failures_ds()
    page = failures.html_failures(ds, {"failure_map": "fm.png", "alpha_threshold": "at.png"})
    assert page.startswith('<h2 id="failures">4. Where methods fail</h2>')
    assert 'src="fm.png"' in page and 'src="at.png"' in page
    assert (
        "RK45 hits its time or step limit at k_ev 1e-8 to 1e-6" in page
        and "BDF completes with a ring missing, extra or misplaced at k_ev 0.01" in page
    )
    assert "alpha* = 849.5; simulated (first ring creeps past one ring spacing) 1304, ratio 1.54" in page
    assert page.count("blows up") == 2 and page.count(">stable<") == 2
    assert "Only ours stay right over the whole k_ev range at a 1 s budget" in page
    found = failures.findings_failures(ds)
    assert "would need 8e4 steps per tau_ev at N = 32" in found["failures"]
    assert "only for k_ev &gt;= 8.5e-5" not in found["alpha"] and "only for k_ev >= 8.5e-5" in found["alpha"]
    assert failures.numbers_failures(ds) == {"alpha_100_k_ev": 8.476e-5, "alpha_threshold": (849.5, 1304.0)}


def test_failure_and_speed_sentences_name_each_method():
    fmap = _failures_ds()
    assert failures.failure_summary(fmap) == {"ours": {}, "RK45": {"stalled": [1e-8, 1e-6]}, "BDF": {"wrong": [1e-2]}}
    sentence = failures.failure_sentence(fmap)
    assert (
        "RK45 hits its time or step limit at k_ev 1e-8 to 1e-6" in sentence
        and "BDF completes with a ring missing, extra or misplaced at k_ev 0.01" in sentence
    )
    assert "ours is right over all of k_ev 1e-8 to 0.01" in sentence
    wp = xr.Dataset(
        {"error": ("point", [1e-4, 1e-7, 1e-5, 3e-7, 2e-6]), "wall_time": ("point", [1e-4, 3e-4, 0.01, 0.03, 0.5])},
        coords={"method": ("point", ["ours", "ours", "RK45", "RK45", "BDF"])},
    )
    speeds = cost.speed_comparison(wp, 1e-6)
    assert speeds["ours"] == (3e-4, 1e-7) and speeds["RK45"] == (0.03, 3e-7)
    assert math.isnan(speeds["BDF"][0]) and speeds["BDF"][1] == 2e-6


def test_rings_html_reads_agreement_and_the_theta_r_zero_note_from_the_dataset():
    ds = _rings_ds()
    page = rings.html_rings(ds, {"rings_overlay": "o.png", "rings_error_bars": "e.png", "rings_vs_kev": "k.png"})
    assert "first four rings within 0.6 %" in page  # the largest |difference| of the slipping scene
    # a difference is a model difference only above the film's error: 0.004, 0.003, 0.006 of 5
    assert rings.model_differences(ds) == (3, 5) and "3 of the 5 measured differences" in page
    assert "2.00e-03 \u00b1 3.0e-03 (within the film&#x27;s error)" in page
    assert "grows from 0.9 % at k_ev = 1e-4 to 22 % at k_ev = 0.01" in page
    assert rings.model_differences(ds, "series") == (8, 9) and "8 of the 9 measured differences exceed it" in page
    assert "9.00e-03 \u00b1 2.0e-02 (within the film&#x27;s error)" in page  # the series table, k_ev = 1e-4
    assert "2.20e-01 \u00b1 1.0e-02<" in page  # k_ev = 0.01's ring 2: a model difference
    assert "within 2 %, for k_ev &lt;= 1e-3 (theta_R = 0.2); at k_ev = 0.01 its rings are 22 % off" in page
    assert "Why theta_R = 0 differs." in page and "0.37 R0 at V = 0.01 V0" in page
    # the other scene's liquid ended inside 0.9 of its line at V = 0.1 V0
    assert "at theta_R = 0.16: at V = 0.1 V0 its liquid ends at r = 0.50 R0 inside the line at 0.80 R0" in page
    assert page.count("<tr>") == 1 + 2 + 1 + 3  # two tables: header and rows
    assert rings.numbers_rings(ds)["theta_r_zero"]["edge_at_0.1"] == 0.76
    found = rings.findings_rings(ds)
    assert found["rings"].endswith(
        "within 0.9 % (k_ev = 1e-4), 1 % (k_ev = 1e-3), 22 % (k_ev = 0.01) of the reduced model's."
    )
    assert "leaves 23 % inside r = 0.5 R0" in found["theta_r_zero"]
    without = _rings_ds(zero=False)
    assert "Why theta_R = 0" not in rings.html_rings(
        without, {"rings_overlay": "o", "rings_error_bars": "e", "rings_vs_kev": "k"}
    )
    assert rings.numbers_rings(without) == {} and "theta_r_zero" not in rings.findings_rings(without)


def test_deposits_read_the_farthest_scene_and_the_dried_range():
    ds = deposits.read_deposits(_deposit_table())
    assert float(ds.deposit_distance_max) == 0.34 and float(ds.deposit_distance_median) == pytest.approx(0.03)
    assert (float(ds.farthest_k_ev), float(ds.farthest_theta_r)) == (1e-3, 0.0)
    assert float(ds.drawn_k_ev) == 1e-3
    assert deposits.numbers_deposits(ds) == {"deposit_distance_max": 0.34, "dried_in_place_range": (0.0055, 0.027)}
    page = deposits.html_deposits(ds, {"deposit_distance": "d.png"})
    assert "Largest over the scenes: 0.34 R0." in page and "here 0.55-2.7 % of the solute" in page
    assert "\u00b1" not in page  # no film error without its variables
    errors = ds.assign(
        innermost_ring_film_error=(("k_ev", "theta_r"), [[2e-3, 1e-3, 1e-3], [1e-3, np.nan, 1e-3]]),
        deposit_distance_film_error=(("k_ev", "theta_r"), [[0.01, 1e-3, 1e-3], [1e-3, np.nan, 1e-3]]),
    )
    page = deposits.html_deposits(errors, {"deposit_distance": "d.png"})
    assert "<td>0.34 \u00b1 0.01</td><td>0.5</td><td>0.51 \u00b1 0.002</td>" in page  # the first scene's row
    assert "film at N = 25 and four times the tolerance" in page and page.count("\u00b1") == 1 + 2 * 5
    assert "furthest apart (0.34 R0) at k_ev = 0.001, theta_R = 0" in page
    assert "comes from the scene: the thin film&#x27;s liquid withdraws inside the stuck line" in page
    assert page.count("<tr>") == 1 + 6 and "7 / 6" in page
    assert "median over 5 scenes" in deposits.findings_deposits(ds)["deposits"]


def test_a_section_without_figures_writes_its_table():
    choice = next(s for s in SECTIONS if s.name == "choice")
    ds = xr.Dataset(
        {
            "theta_r": ("case", [0.2, 0.3]),
            "k_ev": ("case", [1e-3, 0.01]),
            "tolerance": ("case", [0.01, 0.001]),
            "question": ("case", ["multiring", "innermost_ring_radius"]),
            "answer": ("case", ["True", "0.4321"]),
            "model": ("case", ["Eq. 17", "thinfilm (N = 50)"]),
            "seconds": ("case", [1e-6, 2.31]),
            "reason": ("case", ["formula", "parabola off"]),
        }
    )
    assert choice.draw(ds) == {}
    page = choice.html(ds, {})
    assert "<td>theta_R=0.3, k_ev=0.01</td><td>0.001</td>" in page and "<td>2.31</td>" in page
    assert "1 of the 2 questions are answered by a formula at no cost, 1 by the thin film (at most 2.3 s)" in page


# ----------------------------------------------------------------------------- drawing from a Dataset
def _rendered(fig):
    """The figure as an RGB image, and a function: the colour at data point (x, y) of an axes."""
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0

    def colour(ax, x, y):
        px, py = ax.transData.transform((x, y))
        return image[image.shape[0] - int(round(py)), int(round(px))]

    return image, colour


def test_the_failure_map_draws_each_verdict_in_its_colour():
    ds = _failures_ds(theta_rs=(0.1, 0.3))
    ds["outcome"][:, :, 1] = Verdict.FAILED  # the second panel: every method gave up
    fig = failures.draw_failure_map(ds)
    axes = [ax for ax in fig.axes if ax.get_title()]
    _, colour_at = _rendered(fig)
    assert [ax.get_title() for ax in axes] == [r"$\theta_R$ = 0.1", r"$\theta_R$ = 0.3"]
    for panel, ax in enumerate(axes):
        for i in range(ds.sizes["method"]):
            for j in range(ds.sizes["k_ev"]):
                verdict = int(ds.outcome.values[i, j, panel])
                colour = colour_at(ax, j + 0.5, i + 0.5)
                np.testing.assert_allclose(colour, to_rgb(failures.VERDICT_COLOURS[verdict]), atol=2 / 255)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == [f"{v.name.lower()}: {v.message}" for v in Verdict]
    _close(fig)


def test_ring_differences_are_drawn_as_computed():
    ds = _rings_ds()
    fig = rings.draw_rings_vs_kev(ds)
    lines = fig.axes[0].get_lines()
    for ring in (1, 2, 3):
        np.testing.assert_allclose(lines[ring - 1].get_ydata(), np.abs(ds.series_relative_difference[:, ring]))
    assert lines[3].get_ydata()[0] == 0.02  # the tolerance
    for ring in (1, 2, 3):  # the film's error of each ring, dashed
        np.testing.assert_allclose(lines[3 + ring].get_ydata(), ds.series_film_error[:, ring])
        assert lines[3 + ring].get_linestyle() == "--" and lines[3 + ring].get_color() == lines[ring - 1].get_color()
    _close(fig)
    fig = rings.draw_rings_overlay(ds)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 2 and len(shown[0].texts) == 1 and len(shown[1].texts) == 0  # the note at theta_R = 0
    np.testing.assert_allclose(shown[1].get_lines()[1].get_ydata(), ds.deposit_thinfilm.values[1])
    _close(fig)


def test_the_deposit_figure_draws_both_cumulative_deposits():
    ds = deposits.read_deposits(_deposit_table())
    fig = deposits.draw_deposit_distance(ds)
    left, right = fig.axes
    np.testing.assert_allclose(left.get_lines()[0].get_ydata(), [0.34, 0.2])
    assert right.get_title() == r"$F(r)$ at $k_\mathrm{ev}$ = 0.001"
    np.testing.assert_allclose(right.get_lines()[1].get_ydata(), ds.radius.values**2)  # the thin film's F
    _close(fig)


def test_map_cells_are_centred_on_their_points():
    np.testing.assert_allclose(cell_edges([1.0, 2.0, 4.0]), [0.5, 1.5, 3.0, 5.0])
    np.testing.assert_allclose(cell_edges([1e-4, 1e-2], log=True), [1e-5, 1e-3, 1e-1])
    np.testing.assert_allclose(cell_edges([0.3]), [-0.2, 0.8])


# ----------------------------------------------------------------------------- compute on a tiny configuration
def test_the_fit_section_on_a_tiny_map(tmp_path):
    settings = dataclasses.replace(ReportSettings.quick(), fit_rings=(3, 6), fit_sigmas=(1e-3, 3e-2))
    ds = fit.compute_fit(settings)
    assert fit.fit_steps(settings) == 4 and ds.sizes == {"rings": 2, "sigma": 2}
    # the intervals hold the truth, and six rings known to 1e-3 pin theta_R to better than 1 %
    assert (ds.theta_r_lower <= 0.2).all() and (ds.theta_r_upper >= 0.2).all()
    assert float(ds.theta_r_relative_halfwidth[1, 0]) < 0.01
    assert float(ds.width_by_sigma) > 1 and float(ds.width_by_rings) > 1  # wider with more noise, fewer rings
    # the Dataset is the figure's data: it survives netCDF and draws the same
    section = next(s for s in SECTIONS if s.name == "fit")
    page = section.html(ds, {"fit_identifiability": "fi.png"})
    assert page.count("<tr>") == 1 + 4 and "checked in the full report and the tests" in page
    from reduced.contract import write_netcdf

    write_netcdf(ds, tmp_path / "fit.nc")
    with xr.open_dataset(tmp_path / "fit.nc") as back:
        xr.testing.assert_allclose(back, ds)
        assert back.c_k_ev_decades.attrs["units"] == "1"
        assert section.html(back.load(), {"fit_identifiability": "fi.png"}) == page


# ----------------------------------------------------------------------------- the sections' contract
def test_every_section_has_the_three_functions_and_a_unique_anchor():
    assert [s.name for s in SECTIONS] == ["rings", "profile", "cost", "failures", "choice", "fit", "deposits"]
    assert len({s.anchor for s in SECTIONS}) == len(SECTIONS)
    for section in SECTIONS:
        assert section.compute.__name__ == f"compute_{section.name}"
        assert section.draw.__name__ == f"draw_{section.name}"
        assert section.html.__name__ == f"html_{section.name}"


def test_piped_progress_is_one_line_per_stage(capsys):
    progress = ReportProgress()
    for i, name in enumerate(ReportProgress.NAMES):
        bar = progress.stage(name, 2 * i + 1)
        assert bar is None  # no bar when stderr is not a terminal
    progress.close()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == len(ReportProgress.NAMES)
    assert lines[2] == "multiring report 3/10: validity map [5 runs] ..."
    assert lines[0] == "multiring report 1/10: ring positions [1 run] ..."


def test_progress_refuses_a_stage_out_of_order():
    progress = ReportProgress(enabled=False)
    with pytest.raises(ValueError, match="out of order"):
        progress.stage("validity map", 3)


def _vmap(values):
    values = np.asarray(values, dtype=float)
    return xr.Dataset(
        {"ring_difference": (("k_ev", "theta_r"), values)},
        coords={"k_ev": np.geomspace(1e-4, 1e-2, values.shape[0]), "theta_r": np.linspace(0.04, 0.36, values.shape[1])},
    )


def test_agreement_limit_counts_rows_from_the_slowest_evaporation():
    vmap = _vmap([[0.001, np.nan, 0.01], [0.005, 0.019, 0.001], [0.03, 0.001, 0.001], [0.001, 0.001, 0.001]])
    k = vmap.k_ev.values
    assert agreement.agreement_limit(vmap, 0.02) == k[1]  # row 3 fails, row 4 does not count again
    assert agreement.agreement_limit(vmap, 0.02, min_theta_r=0.1) == k[3]  # without the failing column
    assert math.isnan(agreement.agreement_limit(vmap, 0.005))


def test_numbers_read_short():
    assert [text.sci(x) for x in (1e-8, 2.68e-3, 8.476e-5, 0.5, 2.2e8, 0.0)] == [
        "1e-8",
        "2.7e-3",
        "8.5e-5",
        "0.5",
        "2.2e8",
        "0",
    ]
    assert text.span([0.9, 0.1, 0.5]) == "0.1 to 0.9" and text.times(2346.4) == "2,346 times"
    assert text.fmt(math.nan) == "-" and text.fmt(math.inf) == "inf" and text.pct(0.0134) == "1.3 %"


def test_quick_settings_are_a_subset_of_the_full_report():
    quick, full = ReportSettings.quick(), ReportSettings.full()
    assert len(quick.map_k_ev) * len(quick.map_theta_r) <= len(full.map_k_ev) * len(full.map_theta_r)
    assert min(len(quick.map_k_ev), len(quick.map_theta_r), len(quick.failure_k_ev)) >= 8
    assert set(quick.deposit_k_ev) <= set(full.deposit_k_ev) and set(quick.wp_cells) <= set(full.wp_cells)


# ----------------------------------------------------------------------------- the quick report's page
@pytest.mark.slow
def test_report_opens_with_its_conclusions_then_contents_and_ends_with_provenance(quick_report):
    page = quick_report.path.read_text()
    summary, contents, first, last, versions = _order(
        page, 'id="summary"', 'id="contents"', 'id="rings"', 'id="deposits"', 'id="provenance"'
    )
    assert summary < contents < first < last < versions
    assert page.index("<th>package</th>") > versions  # the versions table closes the page
    items = re.findall(r"<li>(.*?)</li>", page[summary:contents])
    assert len(items) >= 7
    n = quick_report.numbers
    opening = " ".join(items)
    # the numbers of this run, not text written in advance
    assert f"k_ev &gt;= {text.sci(n['alpha_100_k_ev'])}" in opening
    assert text.sci(n["alpha_100_k_ev"]) == "8.5e-5"  # Eq. 16 with alpha = 100 on the paper's scene
    assert f"{1e3 * n['speed_at_accuracy'][reduced_methods.OURS]:.3g} ms" in opening
    for method in reduced_methods.SCIPY_METHODS:
        assert method in opening
    assert "RK45 hits its time or step limit" in opening  # RK45 cannot step through k_ev = 1e-8 within the timeout
    assert n["summary"].startswith("Ring agreement:")


@pytest.mark.slow
def test_contents_link_every_section_and_each_ends_with_what_follows(quick_report):
    page = quick_report.path.read_text()
    sections = re.findall(r'<h2 id="([^"]+)">', page)
    links = re.findall(r'<a href="#([^"]+)">', page)
    assert sections[:2] == ["summary", "contents"]
    assert links == sections[2:]
    assert len(links) == 8  # seven sections and the provenance
    # every numbered section closes with its conclusion, before the next heading
    for body in re.split(r'<h2 id="[^"]+">', page)[3:-1]:
        assert body.count('class="conclusion"') == 1
        assert body.rstrip().endswith("</p>") and body.rindex('class="conclusion"') > body.rfind("<figure>")


@pytest.mark.slow
def test_the_theta_r_zero_disagreement_is_explained_with_its_numbers(quick_report):
    facts = quick_report.numbers["theta_r_zero"]
    # the reduced cap carries everything to the stuck line; the film's receding liquid leaves solute behind
    assert facts["reduced_inside_half"] < 1e-6
    assert facts["film_inside_half"] > 0.05
    assert facts["edge_at_0.01"] < facts["edge_at_0.1"] < facts["line_radius"] <= 1.0
    page = quick_report.path.read_text()
    assert "Why theta_R = 0 differs." in page and f"{facts['edge_at_0.01']:.2f} R0 at V = 0.01 V0" in page
    low, high = quick_report.numbers["dried_in_place_range"]
    assert 0 < low <= high < 0.05
    assert "Liquid left at the end of a thin-film run." in page


@pytest.mark.slow
def test_quick_maps_are_fine_enough_to_read(quick_report):
    vmap = quick_report.data["profile"]
    assert vmap.sizes["k_ev"] >= 8 and vmap.sizes["theta_r"] >= 8
    compared = np.isfinite(vmap.ring_difference.values)
    assert compared.sum() >= 32
    assert 0.5 < quick_report.numbers["agreement_fraction"] <= 1.0
    assert quick_report.data["failures"].sizes["k_ev"] >= 8
    imap = quick_report.data["fit"]
    assert imap.sizes["rings"] * imap.sizes["sigma"] >= 24


class _Paths(dict):
    """Figure name -> its file, for any name (the page's HTML without drawing)."""

    def __missing__(self, name):
        return f"{name}.png"


@pytest.mark.slow
def test_each_figure_has_its_data_beside_it(quick_report):
    folder = quick_report.path.parent
    for section in SECTIONS:
        computed = quick_report.data[section.name]
        saved = xr.load_dataset(folder / f"{section.name}.nc")
        assert set(saved.data_vars) == set(computed.data_vars)
        for name, var in computed.data_vars.items():
            assert "units" in var.attrs or "long_name" in var.attrs, f"{section.name}.{name} says not what it is"
            if var.dtype.kind in "fiu":
                np.testing.assert_array_equal(saved[name].values, var.values, err_msg=f"{section.name}.{name}")
        # the section's text is its data written out: the saved file gives the same HTML
        assert section.html(saved, _Paths()) == section.html(computed, _Paths()), section.name
        assert section.html(computed, _Paths()) in quick_report.path.read_text()


@pytest.mark.slow
def test_the_ring_section_on_the_engine_gives_the_serial_loops_numbers():
    """Section 1's films on two workers of the sweep engine hold the bits of its scenes run one by one
    in this process (`rings.film_with_error`, the loop the section ran before the engine)."""
    settings = dataclasses.replace(ReportSettings.quick(), n_cells=16, fig3_theta_r=(0.0, 0.16), k_ev_series=(1e-2,))
    ds = rings.compute_rings(settings, workers=2)
    scenes = [Scene(theta_r=t) for t in settings.fig3_theta_r] + [Scene(k_ev=k) for k in settings.k_ev_series]
    for i, scene in enumerate(scenes):
        red, film, message, error = rings.film_with_error(scene, settings.n_cells)
        radius = np.full(4, np.nan)
        radius[: min(4, reduced.ring_table(red).radius_pin.size)] = reduced.ring_table(red).radius_pin.values[:4]
        if i < len(settings.fig3_theta_r):
            got = ds.isel(theta_r=i)
            np.testing.assert_array_equal(got.ring_difference, agreement.ring_difference(red, film))
            np.testing.assert_array_equal(got.ring_film_error, error / radius)
            np.testing.assert_array_equal(
                got.deposit_thinfilm, agreement.film_deposit_profile(film, rings.PROFILE_EDGES)
            )
            assert str(got.film_outcome.values) == message.split(" at t=")[0]
            if scene.theta_r == 0.0:
                assert rings.zero_facts(ds) == rings.theta_r_zero_facts(red, film)
            else:
                assert (float(got.liquid_edge), float(got.line_radius)) == rings.withdrawn_liquid(film)
        else:
            got = ds.isel(k_ev=i - len(settings.fig3_theta_r))
            np.testing.assert_array_equal(got.series_relative_difference, agreement.ring_difference(red, film))
            np.testing.assert_array_equal(got.series_film_error, error / radius)
            assert float(got.series_max_profile_deviation) == agreement.worst_deviation(film)
    assert np.isfinite(ds.ring_film_error.values[1, 1:]).all()  # the slipping scene's rings 2-4 have their error


def test_a_short_time_axis_is_labelled_at_1_2_5_in_plain_numbers():
    """The work-precision charts' CPU-time axes (often under a decade long, where matplotlib
    labels every minor tick and the labels run into each other)."""
    labels = [cost._seconds(v, None) for v in (0.02, 0.03, 0.05, 0.1, 0.4, 1.0, 2.0, 3.0, 50.0, 0.0)]
    assert labels == ["0.02", "", "0.05", "0.1", "", "1", "2", "", "50", ""]
