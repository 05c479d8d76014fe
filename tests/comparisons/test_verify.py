"""The verification suite: references, verdicts for good, wrong and broken models, the CLI and the plugin."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import reduced
import thinfilm
from comparisons import verify
from comparisons.cli import main
from comparisons.verify import references
from comparisons.verify.examples import scipy_model, shifted_ring
from comparisons.verify.runner import CaseFailure, Runner, evaluate, score

ROOT = Path(__file__).resolve().parents[2]
REFS = verify.load_references()


def _rows(model, case, model_class="cap"):
    return score(evaluate(model, case, model_class), case, model_class, REFS)


def test_every_case_has_a_reference_with_source_and_uncertainty_below_half_the_tolerance():
    for name, case in verify.CASES.items():
        for model_class, checks in case.checks.items():
            stored = REFS["cases"][name][model_class]
            for check in checks:
                entry = stored[check.quantity]
                assert entry["source"] and entry["method"] and entry["uncertainty"] >= 0.0
    assert references.tolerance_problems(REFS) == []


def test_closed_forms_are_what_the_paper_gives():
    """Eq. 20 (R_S = g(theta_R), theta_R > theta_c) and the pinned drop's theta = theta_0 V, t = 1 - V."""
    fig3 = verify.CASES["fig3"].scene
    entry = REFS["cases"]["fig3"]["cap"]["innermost_ring_radius"]
    assert entry["value"] == [float(reduced.theory.g(fig3, 0.32))] and entry["uncertainty"] == 0.0
    # the converged reduced run agrees with Eq. 20 to 1e-9 relative
    assert abs(entry["converged_reduced"][0] / entry["value"][0] - 1.0) < 1e-9
    pinned = REFS["cases"]["pinned"]
    assert pinned["cap"]["angle_at_volume"]["value"] == [0.2] and pinned["cap"]["end_time"]["value"] == [0.99]
    # the film's angle is read from its profile: its reference is the converged film, not Eq. 2
    assert pinned["film"]["angle_at_volume"]["source"].startswith("converged thin-film run")
    # Eq. 21 is asymptotic: stored as a note, 24 % below the converged R_S of Fig. 2
    fig2 = REFS["cases"]["fig2"]["cap"]["innermost_ring_radius"]
    assert 0.7 < fig2["asymptotic"]["value"][0] / fig2["value"][0] < 0.8


def test_richardson_recovers_a_manufactured_limit_and_distrusts_an_oscillating_sequence():
    """f(h) = 1 + 3 h^2 + 5 h^3 on h = 1/10, 1/20, 1/40: order ~2; the extrapolation leaves
    the h^3 term's 1.0e-4 of the finest run's 1.95e-3 (a 19 times smaller error), and the
    uncertainty covers the finest run's error; an oscillating sequence gives its finest
    value and the largest difference."""
    h = np.array([1 / 10, 1 / 20, 1 / 40])
    value, uncertainty, method, orders = references.richardson([[1 + 3 * x**2 + 5 * x**3] for x in h])
    finest_error = 3 * h[-1] ** 2 + 5 * h[-1] ** 3
    assert abs(value[0] - 1.0) < finest_error / 15 and method.startswith("richardson") and 2.0 < orders[0] < 2.3
    assert 0.8 * finest_error < uncertainty < 1.2 * finest_error
    value, uncertainty, method, _ = references.richardson([[1.0], [1.2], [1.1]])
    assert value[0] == 1.1 and uncertainty == pytest.approx(0.2) and method.startswith("finest run")


def test_regenerate_reports_a_reference_that_moved_beyond_its_uncertainty(tmp_path, capsys):
    """A stored value moved by 1e-6 (its uncertainty is 5e-10) is reported, and written back."""
    path = tmp_path / "references.json"
    data = json.loads(json.dumps(REFS))
    data["cases"]["fig3"]["cap"]["ring_radii"]["value"][1] += 1e-6
    references.write_references(data, path)
    status = main(["verify", "--regenerate", "--skip-film", "--cases", "fig3", "--references", str(path)])
    out = capsys.readouterr().out
    assert status == 1 and "fig3/cap/ring_radii" in out and "1 reference(s) moved" in out
    written = references.load_references(path)
    assert written["cases"]["fig3"]["cap"] == REFS["cases"]["fig3"]["cap"] or all(
        abs(a - b) <= 1e-9
        for a, b in zip(
            written["cases"]["fig3"]["cap"]["ring_radii"]["value"], REFS["cases"]["fig3"]["cap"]["ring_radii"]["value"]
        )
    )
    assert written["cases"]["fig2"] == REFS["cases"]["fig2"]  # the other cases are kept as they were
    assert main(["verify", "--regenerate", "--skip-film", "--cases", "fig3", "--references", str(path)]) == 0


def test_the_reduced_model_passes_every_case():
    for name in verify.CASES:
        rows = _rows(verify.reduced_model, name)
        assert [r.message() for r in rows if r.verdict != verify.PASS] == []


def test_reduced_simulate_as_it_is_satisfies_the_protocol():
    """Without its wrapper (no exact deposit, F(r) from the time series) it passes Fig. 2 too."""
    rows = _rows(reduced.simulate, "fig2")
    assert all(r.verdict == verify.PASS for r in rows), [r.message() for r in rows]


def test_the_independent_scipy_model_passes_with_six_or_more_digits():
    """The paper's equations by scipy's LSODA, sharing no code with the kernel: measured 5.3-9.4 digits."""
    for name in ("fig2", "fig3", "pinned", "mountain"):
        rows = _rows(scipy_model.simulate, name)
        assert all(r.verdict == verify.PASS for r in rows), [r.message() for r in rows]
        radii = [r for r in rows if r.quantity in ("ring_radii", "innermost_ring_radius")]
        assert all(r.digits > 5.9 for r in radii)


def test_the_shifted_ring_fails_where_there_is_a_second_ring_and_passes_elsewhere():
    for name in ("fig2", "fig4", "small_k_ev"):
        failed = {r.quantity for r in _rows(shifted_ring.simulate, name) if r.verdict == verify.FAIL}
        assert "ring_radii" in failed
        assert all(r.error == pytest.approx(0.01, rel=1e-3) for r in _rows(shifted_ring.simulate, name)
                   if r.quantity == "ring_radii")  # fmt: skip
    for name in ("pinned", "mountain", "coffee_ring"):
        assert all(r.verdict == verify.PASS for r in _rows(shifted_ring.simulate, name))


def test_assert_case_names_the_reference_and_the_tolerance():
    ds = shifted_ring.simulate(verify.CASES["fig2"].scene)
    with pytest.raises(CaseFailure, match=r"fig2/ring_radii: .* against the reference .* tolerance"):
        verify.assert_case(ds, "fig2")
    rows = verify.assert_case(reduced.simulate(verify.CASES["pinned"].scene), "pinned")
    assert {r.verdict for r in rows} == {verify.PASS}


def test_a_quantity_the_model_cannot_give_is_not_provided():
    ds = reduced.simulate(verify.CASES["fig2"].scene)
    rows = score(verify.runner.measure(ds, "fig2", "film"), "fig2", "film", REFS)
    profile = next(r for r in rows if r.quantity == "height_profile")
    assert profile.verdict == "not provided" and "film_height" in profile.reason


# models of the bad-model tests: each breaks the protocol in one way
def raising(scene):
    raise RuntimeError("the solver diverged")


def wrong_type(scene):
    return {"contact_radius": [1.0]}


def with_nans(scene):
    ds = reduced.simulate(scene)
    radius = ds["contact_radius"].values.copy()
    radius[-1] = np.nan
    return ds.assign(contact_radius=ds["contact_radius"].copy(data=radius))


def hangs(scene):
    import time

    time.sleep(60)


def test_a_raising_model_gets_a_verdict_on_every_case():
    result = verify.verify("tests.comparisons.test_verify:raising", ["pinned", "mountain"], timeout=60)
    assert len(result["rows"]) == 8
    assert all(r.verdict == verify.FAIL and "raised RuntimeError: the solver diverged" in r.reason
               for r in result["rows"])  # fmt: skip


@pytest.mark.slow
def test_bad_models_get_a_verdict_with_the_reason():
    cases = ["pinned"]
    expected = {
        "wrong_type": "wrong schema: the model returned dict",
        "with_nans": "contact_radius holds 1 NaN",
    }
    for function, reason in expected.items():
        result = verify.verify(f"tests.comparisons.test_verify:{function}", cases, timeout=60)
        assert result["rows"] and all(r.verdict == verify.FAIL and reason in r.reason for r in result["rows"])
    result = verify.verify("no_such_package.module:model", cases)
    assert all("does not import: ModuleNotFoundError" in r.reason for r in result["rows"])


@pytest.mark.slow
def test_a_model_past_the_time_limit_is_stopped_and_the_next_case_runs(tmp_path):
    with Runner("tests.comparisons.test_verify:hangs", timeout=3.0) as runner:
        assert "timed out" in runner.run("pinned", "cap")["problem"]
    # a model that passes: exit status 0
    assert main(["verify", "--model", "shifted-ring", "--cases", "pinned,mountain", "--out", str(tmp_path)]) == 0


def test_cli_prints_the_table_writes_json_and_html_and_exits_1_on_a_failure(tmp_path, capsys):
    status = main(["verify", "--model", "shifted-ring", "--cases", "fig2,pinned", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 1
    assert "fig2" in out and "FAIL" in out and "reference +- uncertainty" in out
    record = json.loads((tmp_path / "verify.json").read_text())
    assert {r["verdict"] for r in record["rows"]} == {"pass", "FAIL"}
    assert "Work-precision" in (tmp_path / "verify.html").read_text()


def test_cli_bad_input_is_one_line_with_status_2(tmp_path, capsys):
    assert main(["verify", "--model", "no-colon", "--out", str(tmp_path)]) == 2
    assert "must be package.module:function" in capsys.readouterr().err
    # argparse's own one-line error
    assert main(["verify", "--resolutions", "1", "--out", str(tmp_path)]) == 2
    assert "--resolutions" in capsys.readouterr().err


@pytest.mark.slow
def test_resolutions_give_the_observed_order(tmp_path):
    """The scipy model at rtol 1e-11 / r^4 for r = 0.1, 0.2 (rtol 1e-7, 6e-9): Delta L's error falls faster than 1/r."""
    result = verify.verify("scipy", ["fig4"], resolutions=[0.1, 0.2], timeout=60)
    orders = verify.observed_orders(result["rows"])
    assert any(o["quantity"] == "ring_spacing" and o["order"] > 1.0 for o in orders), orders
    page = verify.html_page(result)
    assert "Observed order of convergence" in page


def _plugin_option():
    names = {e.name for e in metadata.entry_points(group="pytest11")}
    return [] if "multiring" in names else ["-p", "comparisons.verify.plugin"]


def _pytest_plugin(tmp_path, *options):
    (tmp_path / "test_nothing.py").write_text("def test_arithmetic():\n    assert 1 + 1 == 2\n")
    command = [sys.executable, "-m", "pytest", *_plugin_option(), "-p", "no:xdist", "-p", "no:cacheprovider",
               "-q", "--rootdir", str(tmp_path), str(tmp_path), *options]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, env={"PYTHONPATH": str(ROOT),
                          "PATH": "/usr/bin:/bin"}, timeout=600)  # fmt: skip


def test_plugin_runs_one_test_per_case_and_quantity(tmp_path):
    run = _pytest_plugin(tmp_path, "--multiring-model=shifted-ring", "--multiring-cases=fig2,pinned")
    assert run.returncode == 1, run.stdout + run.stderr
    assert "2 failed, 9 passed" in run.stdout
    assert "fig2/ring_radii: [1, 0.72505" in run.stdout and "tolerance" in run.stdout


@pytest.mark.slow
def test_plugin_passes_the_reduced_model_and_the_thin_film(tmp_path):
    run = _pytest_plugin(tmp_path, "--multiring-model=reduced")
    assert run.returncode == 0 and " failed" not in run.stdout, run.stdout
    run = _pytest_plugin(tmp_path, "--multiring-model=thinfilm")
    assert run.returncode == 0 and "10 passed" in run.stdout, run.stdout


def test_the_film_references_follow_from_their_stored_levels():
    """Each film reference is Richardson's estimate of its stored 100, 200, 400-cell levels (the
    file is reproducible from them); the smooth h(r) converges at an observed order of 2.3-4.0
    where trusted; the 100-cell film lies within every tolerance."""
    for name in ("fig2", "pinned"):
        for quantity, entry in REFS["cases"][name]["film"].items():
            if entry["method"] == "exact":
                continue
            value, uncertainty, method, _ = references.richardson(entry["levels"])
            assert np.allclose(value, entry["value"], rtol=1e-14) and uncertainty == pytest.approx(entry["uncertainty"])
            assert entry["method"] in (method, f"thinfilm.converge: {method}")
            check = verify.CASES[name].check("film", quantity)
            assert np.max(np.abs(np.subtract(entry["levels"][0], entry["value"]))) <= check.tolerance(entry["value"])
    orders = [p for p in REFS["cases"]["fig2"]["film"]["height_profile"]["observed_order"] if p is not None and p > 1]
    assert orders and all(2.2 < p < 4.1 for p in orders)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(thinfilm, "converge"), reason="the thin film has no converge here")
def test_film_references_from_thinfilm_converge_agree_with_the_stored_ones():
    """The pinned film's theta(V) and F(r) by thinfilm.converge on 50, 100, 200 cells lie within
    the stored references' uncertainties (measured with 100, 200, 400 cells: within them too)."""
    entries = references.converge_references(thinfilm.converge, "pinned", levels=(0.5, 1.0, 2.0))
    assert set(entries) == {"angle_at_volume", "cumulative_deposit"}
    for quantity, entry in entries.items():
        stored = REFS["cases"]["pinned"]["film"][quantity]
        assert entry["method"].startswith("thinfilm.converge")
        allowed = stored["uncertainty"] + entry["uncertainty"]
        assert np.max(np.abs(np.subtract(entry["value"], stored["value"]))) <= allowed, (quantity, entry, stored)


def test_cli_lists_the_cases_and_what_each_quantity_needs(capsys):
    assert main(["verify", "--list"]) == 0
    out = capsys.readouterr().out
    assert "water_drop: A 1 mm water drop" in out and "film: end_time, angle_at_volume" in out
    assert "height_profile" in out and "film_height, r" in out
