"""The validation report's page: conclusions first, computed; contents; each section's conclusion; progress."""

import math
import re

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from comparisons import agreement, reduced_methods, report
from comparisons.report import ReportProgress, ReportSettings


def _order(text, *needles):
    return [text.index(n) for n in needles]


def test_report_opens_with_its_conclusions_then_contents_and_ends_with_provenance(quick_report):
    text = quick_report.path.read_text()
    summary, contents, first, last, versions = _order(
        text, 'id="summary"', 'id="contents"', 'id="rings"', 'id="deposits"', 'id="provenance"'
    )
    assert summary < contents < first < last < versions
    assert text.index("<th>package</th>") > versions  # the versions table closes the page
    items = re.findall(r"<li>(.*?)</li>", text[summary:contents])
    assert len(items) >= 7
    n = quick_report.numbers
    opening = " ".join(items)
    # the numbers of this run, not text written in advance
    assert f"k_ev &gt;= {report._sci(n['alpha_100_k_ev'])}" in opening
    assert report._sci(n["alpha_100_k_ev"]) == "8.5e-5"  # Eq. 16 with alpha = 100 on the paper's scene
    assert f"{1e3 * n['speed_at_accuracy'][reduced_methods.OURS]:.3g} ms" in opening
    for method in reduced_methods.SCIPY_METHODS:
        assert method in opening
    assert "RK45 is stalled" in opening  # RK45 cannot step through k_ev = 1e-8 within the timeout
    assert n["summary"].startswith("Ring agreement:")


def test_contents_link_every_section_and_each_ends_with_what_follows(quick_report):
    text = quick_report.path.read_text()
    sections = re.findall(r'<h2 id="([^"]+)">', text)
    links = re.findall(r'<a href="#([^"]+)">', text)
    assert sections[:2] == ["summary", "contents"]
    assert links == sections[2:]
    assert len(links) == 8  # seven sections and the provenance
    # every numbered section closes with its conclusion, before the next heading
    for body in re.split(r'<h2 id="[^"]+">', text)[3:-1]:
        assert body.count('class="conclusion"') == 1
        assert body.rstrip().endswith("</p>") and body.rindex('class="conclusion"') > body.rfind("<figure>")


def test_the_theta_r_zero_disagreement_is_explained_with_its_numbers(quick_report):
    facts = quick_report.numbers["theta_r_zero"]
    # the reduced cap carries everything to the stuck line; the film's receding liquid leaves solute behind
    assert facts["reduced_inside_half"] < 1e-6
    assert facts["film_inside_half"] > 0.05
    assert facts["edge_at_0.01"] < facts["edge_at_0.1"] < facts["line_radius"] <= 1.0
    text = quick_report.path.read_text()
    assert "Why theta_R = 0 differs." in text and f"{facts['edge_at_0.01']:.2f} R0 at V = 0.01 V0" in text
    low, high = quick_report.numbers["dried_in_place_range"]
    assert 0 < low <= high < 0.05
    assert "Liquid left at the end of a thin-film run." in text


def test_quick_maps_are_fine_enough_to_read(quick_report):
    vmap = quick_report.numbers["validity_map"]
    assert vmap.sizes["k_ev"] >= 8 and vmap.sizes["theta_r"] >= 8
    compared = np.isfinite(vmap.ring_difference.values)
    assert compared.sum() >= 32
    assert 0.5 < quick_report.numbers["agreement_fraction"] <= 1.0
    assert quick_report.numbers["failure_map"].sizes["k_ev"] >= 8
    imap = quick_report.numbers["fit_identifiability"]
    assert imap.sizes["rings"] * imap.sizes["sigma"] >= 24


def test_the_failure_map_shows_every_category_in_its_colour(quick_report):
    image = imread(quick_report.path.parent / "failure_map.png")[..., :3]
    pixels = image.reshape(-1, 3)
    for colour in report.VERDICT_COLOURS:
        # the legend draws each verdict's patch, whether or not the map has that verdict
        close = np.all(np.abs(pixels - np.array(to_rgb(colour))) < 2 / 255, axis=1)
        assert close.sum() > 50, colour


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


def test_failure_and_speed_sentences_name_each_method():
    verdict = reduced_methods.Verdict
    outcome = np.zeros((3, 4, 1), dtype=np.int8)
    outcome[1, :2, 0] = verdict.STALLED
    outcome[2, 3, 0] = verdict.WRONG
    fmap = xr.Dataset(
        {"outcome": (("method", "k_ev", "theta_r"), outcome)},
        coords={"method": ["ours", "RK45", "BDF"], "k_ev": [1e-8, 1e-6, 1e-4, 1e-2], "theta_r": [0.2]},
        attrs={"rtol": 1e-8, "timeout_s": 1.0},
    )
    assert report.failure_summary(fmap) == {"ours": {}, "RK45": {"stalled": [1e-8, 1e-6]}, "BDF": {"wrong": [1e-2]}}
    sentence = report._failure_sentence(fmap)
    assert "RK45 is stalled at k_ev 1e-8 to 1e-6" in sentence and "BDF is wrong at k_ev 0.01" in sentence
    assert "ours is right over all of k_ev 1e-8 to 0.01" in sentence
    wp = xr.Dataset(
        {"error": ("point", [1e-4, 1e-7, 1e-5, 3e-7, 2e-6]), "wall_time": ("point", [1e-4, 3e-4, 0.01, 0.03, 0.5])},
        coords={"method": ("point", ["ours", "ours", "RK45", "RK45", "BDF"])},
    )
    speeds = report.speed_comparison(wp, 1e-6)
    assert speeds["ours"] == (3e-4, 1e-7) and speeds["RK45"] == (0.03, 3e-7)
    assert math.isnan(speeds["BDF"][0]) and speeds["BDF"][1] == 2e-6


def test_numbers_read_short():
    assert [report._sci(x) for x in (1e-8, 2.68e-3, 8.476e-5, 0.5, 2.2e8, 0.0)] == [
        "1e-8",
        "2.7e-3",
        "8.5e-5",
        "0.5",
        "2.2e8",
        "0",
    ]
    assert report._range([0.9, 0.1, 0.5]) == "0.1 to 0.9" and report._times(2346.4) == "2,346 times"


def test_quick_settings_are_a_subset_of_the_full_report():
    quick, full = ReportSettings.quick(), ReportSettings.full()
    assert len(quick.map_k_ev) * len(quick.map_theta_r) <= len(full.map_k_ev) * len(full.map_theta_r)
    assert min(len(quick.map_k_ev), len(quick.map_theta_r), len(quick.failure_k_ev)) >= 8
