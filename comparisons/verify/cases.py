"""The benchmark cases: named scenes, the quantities each checks, the model classes it applies to.

Each case is a scene of the paper (or one of its limits) and, for each model class it
applies to (`protocol.MODEL_CLASSES`), the quantities it checks with their parameters and
tolerances. The reference values and their uncertainties are data, in ``references.json``
(`references`); the tolerances are part of the case: the error a correct model of the
class is allowed, stated here with the reason, and checked against the reference's
uncertainty when the references are regenerated (a tolerance below the uncertainty could
fail a correct model).

Tolerances of the cap class: a model of the paper's equations integrated to rtol ~ 1e-8
puts ring radii and R_S within ~1e-7 R0; the rules that read theta(V), the end time and
F(r) between samples add the sampling's interpolation error (up to ~1e-4 for the reduced
model's own output), hence the looser bounds there. Tolerances of the film class: the
discretisation error of a 100-cell film against the converged film, measured when the
references were made, with a margin (below).
"""

from __future__ import annotations

import dataclasses
import functools
import math

from reduced import PhysicalDrop, Scene

from .protocol import MODEL_CLASSES, QUANTITIES


@dataclasses.dataclass(frozen=True)
class Check:
    """One quantity of a case for one model class: its parameters and tolerance (|error| <= atol + rtol |ref|)."""

    quantity: str
    params: dict = dataclasses.field(default_factory=dict)
    rtol: float = 0.0
    atol: float = 0.0

    def __post_init__(self):
        if self.quantity not in QUANTITIES:
            raise ValueError(f"quantity={self.quantity!r} must be one of {', '.join(QUANTITIES)}")

    def tolerance(self, reference) -> float:
        """The allowed error against a reference value (the largest component's, for an array)."""
        return self.atol + self.rtol * max(abs(float(v)) for v in reference)


@dataclasses.dataclass(frozen=True)
class Case:
    """A named benchmark: a scene and, per model class, the checks.

    `make_scene` is the scene, or a function that makes it (a drop given in SI units, whose
    conversion runs the reduced model's compiled functions: made on first use only, so that
    a worker process that runs another case does not pay for it).
    """

    name: str
    description: str
    make_scene: object  # Scene, or a function () -> Scene
    checks: dict  # model class -> tuple of Check

    def __post_init__(self):
        unknown = set(self.checks) - set(MODEL_CLASSES)
        if unknown:
            raise ValueError(
                f"case {self.name!r}: model classes {sorted(unknown)} must be among {sorted(MODEL_CLASSES)}"
            )

    @functools.cached_property
    def scene(self) -> Scene:
        """The scene of the case."""
        return self.make_scene if isinstance(self.make_scene, Scene) else self.make_scene()

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(self.checks)

    def check(self, model_class: str, quantity: str) -> Check:
        return next(c for c in self.checks[model_class] if c.quantity == quantity)


PAPER = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=100.0)


def water_drop() -> Scene:
    """A 1 mm water drop (theta_0 = theta_e = 0.4, theta_R = 0.2) losing 5e-13 m^3/s at first
    (tau_ev = V0/|dV/dt(0)| = 628 s), with a nanometre cut-off and a truly pinned stick state."""
    drop = PhysicalDrop(
        radius=1e-3, theta_0=0.4, theta_e=0.4, theta_r=0.2, viscosity=1e-3, surface_tension=0.072,
        cutoff_length=1e-9, evaporation_rate=5e-13,
    )  # fmt: skip
    return drop.scene()


# cap-class tolerances (see the module docstring)
RADII = {"rtol": 1e-6, "atol": 1e-7}
COUNT = {"atol": 0.0}
ANGLE = {"rtol": 5e-4}
TIME = {"rtol": 1e-5}
DEPOSIT = {"atol": 1e-3}
# film-class tolerances: the converged film's uncertainty (its 100, 200, 400-cell sequence
# is not monotone in the ring radii, theta(V), F(r) and t(V): 1.1e-3 R0, 3.8e-5 rad,
# 1.4e-2, 2.6e-4 tau_ev) at most half of each, and the 100-cell film's error within it
# (measured 7e-4 R0, 4.6e-5 rad, 1.1e-2, 1.6e-4 tau_ev, h(r) 1.4e-5 R0)
FILM_RADII = {"rtol": 3e-3}
FILM_ANGLE = {"rtol": 1e-3}
FILM_TIME = {"rtol": 5e-4}
FILM_DEPOSIT = {"atol": 3e-2}
FILM_PROFILE = {"rtol": 1e-3, "atol": 1e-5}

V_HALF = {"volume": 0.5}
F_RADII = {"radii": [0.5, 0.9]}
PROFILE = {"volume": 0.5, "xi": [0.0, 0.3, 0.6, 0.9]}


def _cap(*checks) -> tuple:
    return tuple(Check(q, p, **tol) for q, p, tol in checks)


CASES = {
    case.name: case
    for case in (
        Case(
            "fig2",
            "Fig. 2: stick-slip at k_ev = 1e-3, theta_R = 0.2 (alpha = 100, C = 10)",
            PAPER,
            {
                "cap": _cap(
                    ("ring_radii", {"count": 4}, RADII),
                    ("ring_spacing", {}, RADII),
                    ("innermost_ring_radius", {}, RADII),
                    ("angle_at_volume", V_HALF, ANGLE),
                    ("cumulative_deposit", F_RADII, DEPOSIT),
                    ("end_time", {}, TIME),
                ),
                "film": _cap(
                    ("ring_radii", {"count": 3}, FILM_RADII),
                    ("angle_at_volume", V_HALF, FILM_ANGLE),
                    ("cumulative_deposit", F_RADII, FILM_DEPOSIT),
                    ("end_time", {}, FILM_TIME),
                    ("height_profile", PROFILE, FILM_PROFILE),
                ),
            },
        ),
        Case(
            "fig3",
            "Fig. 3(e): theta_R = 0.32 > theta_c, where R_S = g(theta_R) (Eq. 20)",
            PAPER.replace(theta_r=0.32),
            {
                "cap": _cap(
                    ("ring_radii", {"count": 4}, RADII),
                    ("ring_count", {}, COUNT),
                    ("innermost_ring_radius", {}, RADII),
                )
            },
        ),
        Case(
            "fig4",
            "Fig. 4(b): theta_R = 0.3, k_ev = 1e-2: few, wide rings",
            PAPER.replace(theta_r=0.3, k_ev=1e-2),
            {
                "cap": _cap(
                    ("ring_radii", {"count": 3}, RADII),
                    ("ring_spacing", {}, RADII),
                    ("innermost_ring_radius", {}, RADII),
                    ("cumulative_deposit", F_RADII, DEPOSIT),
                )
            },
        ),
        Case(
            "pinned",
            "A truly pinned drop (alpha = inf, theta_R = 0): R = R0, V = 1 - t, theta = theta_0 V",
            PAPER.replace(theta_r=0.0, alpha=math.inf),
            {
                "cap": _cap(
                    ("ring_radii", {"count": 1}, RADII),
                    ("angle_at_volume", V_HALF, ANGLE),
                    ("end_time", {}, TIME),
                    ("cumulative_deposit", F_RADII, DEPOSIT),
                ),
                "film": _cap(
                    ("end_time", {}, FILM_TIME),
                    ("angle_at_volume", V_HALF, FILM_ANGLE),
                    ("cumulative_deposit", F_RADII, FILM_DEPOSIT),
                    ("height_profile", PROFILE, FILM_PROFILE),
                ),
            },
        ),
        Case(
            "creep",
            "alpha = 100 at k_ev = 1e-5: the stick friction is below the pinning threshold and the line creeps",
            PAPER.replace(k_ev=1e-5),
            {
                "cap": _cap(
                    ("first_depinning_radius", {}, RADII),
                    ("ring_count", {}, COUNT),
                    ("innermost_ring_radius", {}, RADII),
                )
            },
        ),
        Case(
            "coffee_ring",
            "theta_R = 0: one ring (the coffee ring); at alpha = 100 the stuck line creeps inwards",
            PAPER.replace(theta_r=0.0),
            {
                "cap": _cap(
                    ("ring_count", {}, COUNT),
                    ("angle_at_volume", V_HALF, ANGLE),
                    ("end_time", {}, TIME),
                )
            },
        ),
        Case(
            "mountain",
            "theta_R = theta_e: the line never sticks, no ring (a mountain-like deposit)",
            PAPER.replace(theta_r=0.4),
            {
                "cap": _cap(
                    ("ring_count", {}, COUNT),
                    ("angle_at_volume", V_HALF, ANGLE),
                    ("end_time", {}, TIME),
                    ("cumulative_deposit", F_RADII, DEPOSIT),
                )
            },
        ),
        Case(
            "small_k_ev",
            "k_ev = 1e-4 with a truly pinned stick state: many rings down to R_S ~ 4e-3 R0",
            PAPER.replace(k_ev=1e-4, alpha=math.inf),
            {
                "cap": _cap(
                    ("ring_radii", {"count": 6}, RADII),
                    ("ring_count", {}, COUNT),
                    ("innermost_ring_radius", {}, RADII),
                )
            },
        ),
        Case(
            "water_drop",
            "A 1 mm water drop (eta = 1 mPa s, gamma = 72 mN/m, epsilon = 1 nm, tau_ev = 628 s), pinned stick",
            water_drop,
            {
                "cap": _cap(
                    ("ring_radii", {"count": 5}, RADII),
                    ("innermost_ring_radius", {}, RADII),
                    ("end_time", {}, TIME),
                )
            },
        ),
    )
}


def case(name: str) -> Case:
    """The case called `name`, or a ValueError that lists the cases."""
    if name not in CASES:
        raise ValueError(f"case={name!r} must be one of {', '.join(CASES)}")
    return CASES[name]
