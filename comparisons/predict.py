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
from reduced.units import format_length

from .agreement import COMPARISON_ANGLE, film_deposit_profile

QUESTIONS = {
    "multiring": "does the drop leave more than one visible ring?",
    "innermost_ring_radius": "R_S/R0, where the rings end and the solid circle begins",
    "ring_radii": "the pinning radii of the visible rings (R0)",
    "deposit_profile": "the deposit density on 50 annuli of [0, R0]",
    "profile_shape": "whether the drop's profile is a parabola to the tolerance",
}

#: largest |h - parabola| / H of a pinned thin film at V = V0/2, divided by k_ev (measured
#: 6.15, 6.18 and 5.69 at k_ev = 1e-2, 1e-3, 1e-4, N = 100; re-measured in
#: tests/test_comparisons.py)
REDUCED_DEVIATION_PER_K_EV = 6.2


#: the units of each answer (paper units; "" for a yes/no or a sentence)
QUESTION_UNITS = {
    "multiring": "",
    "innermost_ring_radius": "R0",
    "ring_radii": "R0",
    "deposit_profile": "1/R0^2",
    "profile_shape": "",
}


def json_safe(value):
    """`value` with every non-finite float as the string "inf", "-inf" or None (NaN): strict JSON."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def significant_digits(tolerance: float) -> int:
    """Digits that a relative `tolerance` justifies: 1e-2 -> 3, 1e-3 -> 4 (at least 2)."""
    return max(2, math.ceil(-math.log10(tolerance)) + 1)


def format_value(value: float, units: str, tolerance: float, scales: dict | None = None) -> str:
    """A number rounded to the tolerance with its units: the paper's units, or, given a drop's
    `scales`, SI alone (a length in mm, um or nm, an angle in degrees, a density per mm^2).

    A length below the drop's particle size (``scales["particle_size_m"]``, where particles are
    given) is "below the particle size (100 nm)": no deposit is resolved below one particle.
    """
    if not np.isfinite(value):
        return "none"
    digits = significant_digits(tolerance)
    if scales and units == "R0":
        metres = value * scales["R0_m"]
        particle = scales.get("particle_size_m")
        if particle is not None and metres < particle:
            return f"below the particle size ({format_length(particle)})"
        return format_length(metres, digits)
    if scales and units == "rad":
        return f"{math.degrees(value):.{digits}g} deg"
    if scales and units == "1/R0^2":
        return f"{value / (1e3 * scales['R0_m']) ** 2:.{digits}g} 1/mm^2"
    return f"{value:.{digits}g}" + (f" {units}" if units and units != "1" else "")


def drop_scales(drop) -> dict:
    """A drop's scales (`reduced.PhysicalDrop.scales`) with its particle size where particles are given."""
    scales = drop.scales()
    if drop.particles is not None:
        scales["particle_size_m"] = drop.particles.size
    return scales


@dataclasses.dataclass(frozen=True)
class Prediction:
    """An answer, the model that gave it, why that model, and what it cost."""

    question: str
    answer: object
    model: str
    reason: str
    seconds: float
    tolerance: float = 1e-2
    #: the reduced model's value beside an analytic answer (None when a simulation answered)
    simulated: object = None

    @property
    def units(self) -> str:
        """The answer's units (paper units)."""
        return QUESTION_UNITS[self.question]

    def formatted_answer(self, scales: dict | None = None) -> str:
        """The answer rounded to the tolerance, with units (and SI, given a drop's scales)."""
        text = self._format(self.answer, scales)
        if self.simulated is not None:
            text += f" (simulated: {self._format(self.simulated, scales)})"
        return text

    def _format(self, answer, scales):
        if isinstance(answer, (bool, np.bool_)):
            return "yes" if answer else "no"
        if isinstance(answer, np.ndarray):
            if answer.size == 0:
                return "none"
            shown = [format_value(float(v), self.units, self.tolerance, scales) for v in answer[:8]]
            more = f", ... ({answer.size} values in all; every one in predict.json)" if answer.size > 8 else ""
            return ", ".join(shown) + more
        if isinstance(answer, (float, np.floating)):
            return format_value(float(answer), self.units, self.tolerance, scales)
        return str(answer)

    def summary(self, scales: dict | None = None) -> str:
        """Three lines: the answer, the model and its cost, and why that model."""
        return (
            f"{self.question}: {self.formatted_answer(scales)}\n"
            f"  model: {self.model} ({1e3 * self.seconds:.3g} ms)\n  why: {self.reason}"
        )

    def as_dict(self) -> dict:
        """The prediction as JSON-safe values (NaN as None)."""
        answer = self.answer
        if isinstance(answer, np.ndarray):
            answer = [None if not np.isfinite(v) else float(v) for v in answer]
        elif isinstance(answer, (bool, np.bool_)):
            answer = bool(answer)
        elif isinstance(answer, (float, np.floating)):
            answer = float(answer) if np.isfinite(answer) else None
        return {
            "question": self.question,
            "answer": answer,
            "units": self.units,
            "model": self.model,
            "reason": self.reason,
            "seconds": self.seconds,
            "tolerance": self.tolerance,
            "simulated": json_safe(self.simulated.item() if hasattr(self.simulated, "item") else self.simulated),
        }


def reduced_error_estimate(scene: Scene) -> float:
    """Estimated relative error of the reduced model's parabola for a scene."""
    return REDUCED_DEVIATION_PER_K_EV * scene.k_ev


def predict(scene: Scene, question: str, tolerance: float = 1e-2, thin_film_cells: int = 100, drop=None) -> Prediction:
    """Answer `question` (one of QUESTIONS) for `scene` to `tolerance` (relative), cheaply.

    `drop` (a `reduced.PhysicalDrop` whose scene is `scene`) decides the visible rings of a
    simulated answer by its particles (`reduced.PhysicalDrop.ring_table`), where it has them.
    """
    rings_of = reduced.ring_table if drop is None else drop.ring_table
    if question not in QUESTIONS:
        raise ValueError(f"question={question!r} must be one of {sorted(QUESTIONS)}")
    reduced.check_range("tolerance", tolerance, 0.0, 1.0, low_open=True)
    theory.warn_if_creeping(scene)
    start = time.perf_counter()
    answer, model, reason = _answer(scene, question, tolerance, thin_film_cells, rings_of)
    seconds = time.perf_counter() - start
    simulated = None
    if model.startswith("Eq."):  # beside a formula, what the reduced model gives (~1 ms more)
        if drop is None:
            summary = reduced.run_summary(scene)
            simulated = summary["ring_count"] >= 2 if question == "multiring" else summary["innermost_ring_radius"]
        else:  # the visible rings by the drop's particles
            rings = drop.ring_table(reduced.simulate(scene))
            simulated = int(rings.ring_count) >= 2 if question == "multiring" else float(rings.innermost_ring_radius)
    return Prediction(question, answer, model, reason, seconds, tolerance, simulated)


def _answer(scene, question, tolerance, thin_film_cells, rings_of):
    pins = scene.alpha >= 10.0 * theory.alpha_pinning_threshold(scene)
    estimate = reduced_error_estimate(scene)
    reduced_ok = estimate <= tolerance
    why_reduced = (
        f"the reduced model's estimated error, 6.2 k_ev = {estimate:.2g} (a typical deviation of the film from the"
        f" parabola on pinned drops), is within the tolerance {tolerance:g}"
        if reduced_ok
        else f"the reduced model's estimated error, 6.2 k_ev = {estimate:.2g} (a typical deviation of the film from"
        f" the parabola on pinned drops), is above the tolerance {tolerance:g}"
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
        rings = rings_of(reduced.simulate(scene))
        count = int(rings.ring_count)
        return (
            count >= 2,
            "reduced",
            f"near the Eq. 17 boundary or a creeping line: the simulation decides ({count} visible rings"
            f" of {int(rings.stick_phase_count)} stick phases)",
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
        return _ring_answer(rings_of(ds), question), "reduced", why_reduced
    if question == "profile_shape" and reduced_ok:
        return True, "reduced", why_reduced
    return _thin_film_answer(scene, question, thin_film_cells, why_reduced, rings_of)


def _ring_answer(rings, question):
    """R_S, or the pinning radii of the visible rings (those a person would count)."""
    if question == "innermost_ring_radius":
        return float(rings.innermost_ring_radius)
    return rings.radius_pin.values[rings.visible.values == 1]


def _thin_film_answer(scene, question, n_cells, why_reduced, rings_of):
    ds = thinfilm.simulate(scene, n_cells=n_cells, angle=COMPARISON_ANGLE, progress=False)
    rings = rings_of(ds)
    if question == "deposit_profile":
        value = film_deposit_profile(ds, np.linspace(0, 1, 51))
    elif question in ("innermost_ring_radius", "ring_radii"):
        value = _ring_answer(rings, question)
    else:
        deviation = float(ds.profile_deviation_max.max())
        value = (
            f"this film's largest deviation from the parabola over the whole run, max |h - parabola| / height ="
            f" {deviation:.3g} (the worst instant of the run; the estimate 6.2 k_ev is a typical value)"
        )
    return value, f"thinfilm (N={n_cells})", why_reduced
