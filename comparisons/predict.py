"""Model no more than a scene needs: answer a question with the cheapest valid model.

The ladder, cheapest first: an analytic result of the paper (microseconds), the reduced
model (about a millisecond), the thin film (seconds). A rung is used only where its error
for the question is known to be below the requested tolerance:

- Eq. 17 (multi-ring or not) assumes the first depinning is at R0: the line must pin
  (alpha at least 10 times the Eq. 16 threshold) and k_ev must not sit within the
  tolerance of the boundary (finite alpha moves it by the stick creep, ~0.3 % at alpha=100).
- Eq. 20 (R_S for theta_R > theta_c) is the exact limit of the accumulation of stick-slip
  cycles (measured error 1e-9 at k_ev = 0.01, theta_R = 0.3); Eq. 21 (theta_R <= theta_c) is
  an estimate, off by ~25 % in the paper's scene, used only for tolerances of 50 % or more.
- The reduced model assumes a parabolic drop. Its error is estimated by the thin film's
  largest deviation from the parabola, which grows in proportion to k_ev
  (`REDUCED_DEVIATION_PER_K_EV`, measured by `comparisons.agreement` on pinned drops).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

import reduced
import thinfilm
from reduced import Scene, theory

from .agreement import COMPARISON_ANGLE, film_deposit_profile

QUESTIONS = {
    "multiring": "does the drop leave more than one ring?",
    "innermost_ring_radius": "R_S/R0, where the rings end and the solid circle begins",
    "ring_radii": "the pinning radii of the rings (R0)",
    "deposit_profile": "the deposit density on 50 annuli of [0, R0]",
    "profile_shape": "whether the drop's profile is a parabola to the tolerance",
}

#: largest |h - parabola| / H of a pinned thin film at V = V0/2, divided by k_ev (measured
#: 6.15, 6.18 and 5.69 at k_ev = 1e-2, 1e-3, 1e-4, N = 100; re-measured in
#: tests/test_comparisons.py)
REDUCED_DEVIATION_PER_K_EV = 6.2


@dataclasses.dataclass(frozen=True)
class Prediction:
    """An answer, the model that gave it, why that model, and what it cost."""

    question: str
    answer: object
    model: str
    reason: str
    seconds: float

    def summary(self) -> str:
        answer = self.answer
        if isinstance(answer, np.ndarray):
            answer = np.array2string(answer, precision=6, threshold=8)
        return f"{self.question}: {answer}\n  model: {self.model} ({1e3 * self.seconds:.3g} ms)\n  why: {self.reason}"


def reduced_error_estimate(scene: Scene) -> float:
    """Estimated relative error of the reduced model's parabola for a scene."""
    return REDUCED_DEVIATION_PER_K_EV * scene.k_ev


def predict(scene: Scene, question: str, tolerance: float = 1e-2, thin_film_cells: int = 100) -> Prediction:
    """Answer `question` (one of QUESTIONS) for `scene` to `tolerance` (relative), cheaply."""
    if question not in QUESTIONS:
        raise ValueError(f"question={question!r} must be one of {sorted(QUESTIONS)}")
    reduced.check_range("tolerance", tolerance, 0.0, 1.0, low_open=True)
    start = time.perf_counter()
    answer, model, reason = _answer(scene, question, tolerance, thin_film_cells)
    return Prediction(question, answer, model, reason, time.perf_counter() - start)


def _answer(scene, question, tolerance, thin_film_cells):
    pins = scene.alpha >= 10.0 * theory.alpha_pinning_threshold(scene)
    estimate = reduced_error_estimate(scene)
    reduced_ok = estimate <= tolerance
    why_reduced = (
        f"the parabola holds to ~{estimate:.2g} (6.2 k_ev) <= tolerance {tolerance:g}"
        if reduced_ok
        else f"the parabola is off by ~{estimate:.2g} (6.2 k_ev) > tolerance {tolerance:g}"
    )
    if question == "multiring":
        k_c = theory.critical_k_ev(scene)
        margin = max(tolerance, 0.01)
        if pins and k_c > 0 and abs(scene.k_ev / k_c - 1.0) > margin:
            return (
                theory.multiring_possible(scene),
                "Eq. 17",
                f"the line pins (alpha >= 10 x Eq. 16 threshold) and k_ev/k_c = {scene.k_ev / k_c:.3g}"
                f" is not within {margin:g} of the boundary",
            )
        if k_c == 0:
            return False, "Eq. 17", "theta_R = 0 or theta_e: no second ring at any k_ev"
        count = reduced.run_summary(scene)["ring_count"]
        return (
            count >= 2,
            "reduced",
            (f"near the Eq. 17 boundary or a creeping line: the simulation decides ({count} stick phases)"),
        )
    if question == "innermost_ring_radius":
        if pins and theory.multiring_possible(scene):
            if scene.theta_r > scene.theta_c and tolerance >= 1e-3:
                return (
                    theory.innermost_ring_radius(scene),
                    "Eq. 20",
                    "theta_R > theta_c: R_S = g(theta_R) is the exact limit",
                )
            if scene.theta_r <= scene.theta_c and tolerance >= 0.5:
                return (
                    theory.innermost_ring_radius(scene),
                    "Eq. 21",
                    "theta_R <= theta_c: the estimate g(theta_c), ~25 % error",
                )
    if question in ("innermost_ring_radius", "ring_radii", "deposit_profile") and reduced_ok:
        ds = reduced.simulate(scene)
        if question == "deposit_profile":
            return reduced.deposit_profile(ds, np.linspace(0, 1, 51)).values, "reduced", why_reduced
        rings = reduced.ring_table(ds)
        value = float(rings.innermost_ring_radius) if question == "innermost_ring_radius" else rings.radius_pin.values
        return value, "reduced", why_reduced
    if question == "profile_shape" and reduced_ok:
        return True, "reduced", why_reduced
    return _thin_film_answer(scene, question, thin_film_cells, why_reduced)


def _thin_film_answer(scene, question, n_cells, why_reduced):
    ds = thinfilm.simulate(scene, n_cells=n_cells, angle=COMPARISON_ANGLE, progress=False)
    rings = reduced.ring_table(ds)
    if question == "deposit_profile":
        value = film_deposit_profile(ds, np.linspace(0, 1, 51))
    elif question == "innermost_ring_radius":
        value = float(rings.innermost_ring_radius) if rings.sizes["ring"] else math.nan
    elif question == "ring_radii":
        value = rings.radius_pin.values
    else:
        deviation = float(ds.profile_deviation_max.max())
        value = f"largest deviation from the parabola {deviation:.3g}"
    return value, f"thinfilm (N={n_cells})", why_reduced
