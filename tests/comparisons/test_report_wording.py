"""The report reads cleanly: no nan, no numpy reprs, no install hints inside a sentence, verdicts in words."""

import numpy as np
import xarray as xr

from comparisons.report import choice, cost, deposits
from reduced import Outcome


def test_a_list_answer_is_written_as_numbers_not_numpy_s_repr():
    assert choice._answer_text(np.array([1.0, 0.71512, 0.499, 0.33461])) == "1, 0.7151, 0.499, 0.3346"
    long = choice._answer_text(np.linspace(1.0, 0.5, 6))
    assert long == "1, 0.9, 0.8, 0.7, ... (6 in all)" and "[" not in long


def test_r_s_without_a_ring_is_none_not_nan():
    dims = ("k_ev", "theta_r")
    shape = (1, 2)
    radius = np.linspace(0.0, 1.0, 3)
    table = xr.Dataset(
        {
            "deposit_distance": (dims, [[0.01, 0.02]]),
            "innermost_ring_reduced": (dims, [[0.5, np.nan]]),  # theta_R = theta_e: a mountain, no ring
            "innermost_ring_thinfilm": (dims, [[0.51, np.nan]]),
            "rings_reduced": (dims, [[3, 0]]),
            "rings_thinfilm": (dims, [[3, 0]]),
            "dried_in_place": (dims, [[0.01, 0.02]]),
            "film_outcome": (dims, np.full(shape, int(Outcome.COMPLETED), dtype=np.int8)),
            "cumulative_reduced": ((*dims, "radius"), np.broadcast_to(radius, (*shape, 3))),
            "cumulative_thinfilm": ((*dims, "radius"), np.broadcast_to(radius**2, (*shape, 3))),
        },
        coords={"k_ev": [1e-3], "theta_r": [0.2, 0.4], "radius": radius},
        attrs={"n_cells": 50, "angle": "fit"},
    )
    page = deposits.html_deposits(deposits.read_deposits(table), {"deposit_distance": "d.png"})
    assert "nan" not in page and page.count("none (no ring)") == 2


def test_the_peer_s_install_hint_is_a_note_not_part_of_the_speed_sentence():
    ours = "reduced (DOP853 + Rodas4, ln V)"
    ds = xr.Dataset(
        {"speed_seconds": ("method", [3e-4, 0.03]), "speed_error": ("method", [1e-7, 3e-7])},
        coords={"method": [ours, "RK45"]},
        attrs={"ours": ours, "speed_accuracy": 1e-6, "peer": "numbalsoda is not installed; install the 'bench' extra"},
    )
    sentence = cost.speed_sentence(ds)
    assert "install" not in sentence and "was not run: see the note below the formulas" in sentence
