"""The multi-ring boundary of a sweep against Eq. 17, and the phase diagram."""

from __future__ import annotations

import numpy as np
import pytest

import reduced
from reduced import sweep
from reduced.phase import boundary_disagreement, simulated_critical_k_ev
from reduced.plotting import plot_phase_diagram

# the grids span the creeping region of the paper's alpha = 100 on purpose: its CreepWarning
# is part of these scenes, not of what the tests check
pytestmark = pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")


def test_without_creep_the_boundary_is_eq17():
    """alpha = inf: the line cannot move in stick, which is Eq. 17's assumption."""
    ds = sweep(
        reduced.Scene(alpha=float("inf")),
        theta_r_ratio=np.linspace(0, 1, 25),
        k_ev=np.geomspace(1e-5, 1e-1, 25),
    )
    mismatch = (ds["stick_phase_count"] >= 2) != (ds["multiring_theory"] == 1)
    assert int(mismatch.sum()) == 0  # a 200 x 200 map has none either
    # next to the boundary the second ring carries almost no solute: pinned again, not visible
    assert (ds["ring_count"] <= ds["stick_phase_count"]).all()
    faint = (ds["stick_phase_count"] >= 2) & (ds["ring_count"] < 2)
    assert 0 < int(faint.sum()) <= 3
    assert boundary_disagreement(ds).sizes["point"] == 0
    # both kinds of point occur, so the comparison has a boundary to test
    assert 0 < int(ds["multiring_theory"].sum()) < ds["multiring_theory"].size


def test_with_creep_small_receding_angles_leave_eq17():
    """alpha = 100: the stuck line creeps inside R0 and depins where it cannot pin again."""
    ds = sweep(
        reduced.Scene(alpha=100.0),
        theta_r_ratio=np.linspace(0.0, 0.1, 41),
        k_ev=np.geomspace(1e-5, 1e-3, 21),
    )
    off = boundary_disagreement(ds)
    assert off.sizes["point"] >= 10
    assert (off["theta_r_ratio"] < 0.07).all()
    # Eq. 17 said multi-ring; the run gave one ring, because R_d < g(theta_R) (Eq. 19)
    assert (off["multiring_theory"] == 1).all() and (off["stick_phase_count"] == 1).all()
    assert off["explained_by_creep"].all()
    assert (off["first_depinning_radius"] < 0.9).all()
    # elsewhere the boundary agrees with Eq. 17 within the grid spacing
    wide = ds.sel(theta_r_ratio=ds["theta_r_ratio"] >= 0.07)
    assert boundary_disagreement(wide, explain=False).sizes["point"] == 0


def test_phase_diagram_of_any_pair_of_axes(tmp_path, drawn):
    ds = sweep(
        reduced.Scene(),
        theta_r_ratio=np.linspace(0, 1, 6),
        k_ev=np.geomspace(1e-5, 1e-1, 5),
        alpha=[10.0, float("inf")],
    )
    ax = plot_phase_diagram(ds, x="k_ev", y="theta_r_ratio", alpha=np.inf)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "linear"
    assert "alpha=inf" in ax.get_title()
    ax.figure.savefig(tmp_path / "a.png")
    drawn(tmp_path / "a.png")
    ax = plot_phase_diagram(ds, x="alpha", y="theta_r_ratio")
    assert "k_ev=1e-05" in ax.get_title()
    for kwargs, words in [
        ({"x": "C"}, "x='C' is not an axis"),
        ({"x": "k_ev", "y": "k_ev"}, "both 'k_ev'"),
        ({"C": 3.0}, "are not axes"),
    ]:
        with pytest.raises(ValueError, match=words):
            plot_phase_diagram(ds, **kwargs)


def test_creep_shifts_the_boundary_as_one_over_alpha():
    """The simulated critical k_ev: Eq. 17's for alpha = inf, below it by O(1/alpha) else."""
    scene = reduced.Scene(theta_r=0.1 * 0.4)
    predicted = reduced.theory.critical_k_ev(scene)
    exact = simulated_critical_k_ev(scene.replace(alpha=float("inf")), rtol=1e-8)
    assert exact == pytest.approx(predicted, rel=1e-6)
    shifts = [1.0 - simulated_critical_k_ev(scene.replace(alpha=a), rtol=1e-7) / predicted for a in (100.0, 1000.0)]
    assert 0.01 < shifts[0] < 0.05  # 2.7 %, less than a 200-point log grid's step (4.6 %)
    slope = np.log(shifts[1] / shifts[0]) / np.log(10.0)
    assert slope == pytest.approx(-1.0, abs=0.1)
