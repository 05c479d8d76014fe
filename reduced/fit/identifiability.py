"""What the rings determine and what they do not, in sentences (the ``identifiability`` attr)."""

from __future__ import annotations

from ..contract import DEFAULT_C
from .estimate import Estimate
from .inputs import FitSettings
from .problem import LOG10_ALPHA_RANGE
from .profile import delta_chi2

_PRODUCT_PARAMETERS = ("c_k_ev", "k_ev", "C")


def identifiability(
    rows,
    settings: FitSettings,
    estimate: Estimate,
    *,
    rings: int,
    resolution,
    model_count: int,
    dof: int,
    p_value,
    alpha_sentence: str = "",
) -> str:
    """One sentence per parameter (rows of (name, (value, lo, hi, lo_open, hi_open), units)), then the rest.

    `rings` is the number measured, `resolution` the resolved spacing (or None),
    `model_count` the fitted model's ring count.
    """
    pct = f"{100 * settings.level:g} %"
    lines = [_interval_sentence(name, row, units, pct) for name, row, units in rows]
    lines.append(_product_sentence(settings))
    given = "theta_e, theta_0, friction" + ("" if settings.fit_alpha else f", alpha = {settings.alpha_label}")
    lines.append(f"Given, not fitted: {given}.")
    if settings.fit_alpha:
        lines.append(_pinned_sentence(estimate.pinned_delta, settings.level))
        if alpha_sentence:
            lines.append(alpha_sentence)
    if estimate.quadratic:
        lines.append(
            f"The likelihood is far from quadratic in {', '.join(estimate.quadratic)} (the profile interval differs"
            " from the local curvature's by more than 2x, a curved or split valley): the intervals are honest"
            " profile intervals but hold their nominal coverage only approximately; more rings or a smaller"
            " sigma make them reliable (see the chi2 surface)."
        )
    lines.extend(_model_ring_sentences(rings, model_count, resolution))
    lines.append(_goodness_sentence(rings, dof, estimate.chi2_min, p_value, settings.fit_alpha))
    return "\n".join(lines)


def _interval_sentence(name: str, row: tuple, units: str, pct: str) -> str:
    value, lo, hi, lo_open, hi_open = row
    unit = f" {units}" if units != "1" else ""
    if lo_open and hi_open:
        return f"{name} is not determined: every value searched fits within the {pct} threshold."
    if lo_open:
        why = ""
        if name in _PRODUCT_PARAMETERS:
            why = ": smaller values give the slow-evaporation rings of Eq. 15, which do not depend on it"
        return f"{name} <= {hi:.4g}{unit} ({pct}; only an upper bound{why}); best fit {value:.4g}."
    if hi_open:
        why = ": as good as a pinned line" if name == "alpha" else ""
        return f"{name} >= {lo:.4g}{unit} ({pct}; only a lower bound{why}); best fit {value:.4g}."
    return f"{name} = {value:.4g} in [{lo:.4g}, {hi:.4g}]{unit} ({pct} profile-likelihood interval)."


def _product_sentence(settings: FitSettings) -> str:
    if settings.k_ev is not None:
        return f"C and k_ev enter only as C k_ev: C = C k_ev / k_ev with k_ev = {settings.k_ev:g} given."
    if settings.C is not None:
        return f"C and k_ev enter only as C k_ev: k_ev = C k_ev / C with C = {settings.C:g} given."
    return (
        "C and k_ev enter only as C k_ev, which the rings determine; k_ev is quoted for the assumed"
        f" C = {DEFAULT_C:g} (the paper gives none) and scales as 1/C."
    )


def _pinned_sentence(pinned_delta: float, level: float) -> str:
    pinned = pinned_delta < delta_chi2(level)
    return (
        f"A pinned line (alpha = 1e{LOG10_ALPHA_RANGE[1]:g}) fits worse by delta chi2 = {pinned_delta:.3g}:"
        f" {'consistent with a pinned line' if pinned else 'the line was not pinned'} at {100 * level:g} %."
    )


def _model_ring_sentences(rings: int, model_count: int, resolution) -> list[str]:
    if model_count > rings:
        unresolved = (
            f"spaced below the resolution {resolution:.3g} R0"
            if resolution is not None
            else "not used; give the resolution to use their absence"
        )
        inner = model_count - rings
        return [
            f"The fitted model has {model_count} rings: the {rings} measured are its outermost, the inner {inner}"
            f" {'is' if inner == 1 else 'are'} taken as unresolved ({unresolved})."
        ]
    if model_count < rings:
        return [f"The fitted model has only {model_count} rings for the {rings} measured: it cannot produce them all."]
    return []


def _goodness_sentence(rings: int, dof: int, chi2_min: float, p_value: float, fit_alpha: bool) -> str:
    if dof <= 0:
        return (
            f"{rings} rings for {rings - dof} fitted quantities: no degree of freedom is left to test the model on"
            " these rings."
        )
    verdict = (
        "the residuals are consistent with sigma"
        if p_value >= 1e-3
        else "the residuals are larger than sigma allows: the model with what is given does not describe"
        " these rings, or sigma is too small" + ("; fitting alpha too may help" if not fit_alpha else "")
    )
    return f"chi2 = {chi2_min:.3g} for {dof} degrees of freedom (p = {p_value:.3g}): {verdict}."
