"""A drop given in SI units, and the dimensionless numbers the paper builds from it."""

from __future__ import annotations

import dataclasses
import math

from .contract import Scene, check_range
from .simulate import run_summary


@dataclasses.dataclass(frozen=True, kw_only=True)
class PhysicalDrop:
    """A drop in SI units; `scene()` gives the paper's dimensionless scene.

    Exactly one of `evaporation_rate` and `drying_time` must be given.

    Parameters
    ----------
    radius : float
        Initial contact radius R0 (m).
    theta_0, theta_e, theta_r : float
        Initial, equilibrium and receding contact angles (rad).
    viscosity : float
        Dynamic viscosity eta (Pa s).
    surface_tension : float
        Liquid-vapour surface tension gamma (N/m).
    evaporation_rate : float, optional
        Initial rate of volume loss |dV/dt(0)| (m^3/s).
    drying_time : float, optional
        Total time the drop takes to dry (s). Since dV/dt ~ R (Eq. 3), this depends on how
        the line moves, so tau_ev = V0/|dV/dt(0)| is solved for such that the reduced
        model's drying time, t_end(k_ev) tau_ev, equals it (a pinned drop has
        t_end = tau_ev).
    cutoff_length : float
        Molecular cut-off epsilon (m) of the contact-line dissipation; C = ln(R0/2 eps) - 1.
    alpha : float
        Stick-state friction ratio k_cl (dimensionless).
    """

    radius: float
    theta_0: float
    theta_e: float
    theta_r: float
    viscosity: float
    surface_tension: float
    cutoff_length: float
    evaporation_rate: float | None = None
    drying_time: float | None = None
    alpha: float = 100.0

    def __post_init__(self):
        for name in ("radius", "viscosity", "surface_tension", "cutoff_length"):
            check_range(name, getattr(self, name), 0.0, low_open=True)
        if (self.evaporation_rate is None) == (self.drying_time is None):
            raise ValueError(
                "give exactly one of evaporation_rate (m^3/s) and drying_time (s); got"
                f" evaporation_rate={self.evaporation_rate!r}, drying_time={self.drying_time!r}"
            )
        if self.evaporation_rate is not None:
            check_range("evaporation_rate", self.evaporation_rate, 0.0, low_open=True)
        else:
            check_range("drying_time", self.drying_time, 0.0, low_open=True)
        if self.cutoff_length * 2.0 * math.e >= self.radius:
            raise ValueError(
                f"cutoff_length={self.cutoff_length!r} must be below radius/(2e)="
                f"{self.radius / (2 * math.e):.3g} m so that C = ln(R0/2 eps) - 1 > 0"
            )

    @property
    def volume(self) -> float:
        """Initial volume V0 = pi theta_0 R0^3 / 4 (m^3), Eq. 2."""
        return math.pi * self.theta_0 * self.radius**3 / 4.0

    @property
    def evaporation_time(self) -> float:
        """tau_ev = V0 / |dV/dt(0)| (s)."""
        if self.drying_time is None:
            return self.volume / self.evaporation_rate
        return self._evaporation_time_from_drying_time()

    def _evaporation_time_from_drying_time(self) -> float:
        # tau_ev = drying_time / T(k_ev) with k_ev = tau_re / tau_ev and T the dimensionless
        # drying time of the model; T varies slowly with k_ev, so fixed-point iteration on
        # tau_ev converges in a few steps.
        tau_ev = float(self.drying_time)
        for _ in range(50):
            scene = self._scene_for(self.relaxation_time / tau_ev)
            new = float(self.drying_time) / run_summary(scene)["drying_time"]
            if abs(new - tau_ev) <= 1e-12 * tau_ev:
                return new
            tau_ev = new
        raise ValueError(f"drying_time={self.drying_time!r}: no consistent evaporation time found")

    @property
    def relaxation_time(self) -> float:
        """tau_re = eta V0^(1/3) / (gamma theta_e^3) (s)."""
        return self.viscosity * self.volume ** (1.0 / 3.0) / (self.surface_tension * self.theta_e**3)

    @property
    def k_ev(self) -> float:
        """tau_re / tau_ev (dimensionless)."""
        return self.relaxation_time / self.evaporation_time

    @property
    def C(self) -> float:
        """ln(R0 / 2 epsilon) - 1 (dimensionless)."""
        return math.log(self.radius / (2.0 * self.cutoff_length)) - 1.0

    def _scene_for(self, k_ev: float) -> Scene:
        return Scene(
            theta_0=self.theta_0,
            theta_e=self.theta_e,
            theta_r=self.theta_r,
            k_ev=k_ev,
            C=self.C,
            alpha=self.alpha,
        )

    def scene(self) -> Scene:
        """The dimensionless scene of this drop."""
        return self._scene_for(self.k_ev)

    def summary(self) -> dict:
        """The derived quantities, by name (SI units; k_ev and C dimensionless)."""
        tau_ev = self.evaporation_time
        return {
            "volume_m3": self.volume,
            "evaporation_time_s": tau_ev,
            "relaxation_time_s": self.relaxation_time,
            "initial_evaporation_rate_m3_per_s": self.volume / tau_ev,
            "k_ev": self.relaxation_time / tau_ev,
            "C": self.C,
        }
