"""A drop given in SI units, the dimensionless numbers the paper builds from it, and the way back.

`PhysicalDrop` takes the quantities an experimenter measures (numbers in SI units, or
strings and pint quantities with units, see `reduced.units`) and gives the paper's scene;
`to_physical` turns any result in the paper's units (R0, V0, tau_ev) into SI units using
the scales a drop's run records in its attributes (``scale_R0_m``, ``scale_V0_m3``,
``scale_tau_ev_s``, ``scale_tau_re_s``).

A drop given in SI units pins truly (alpha = inf) unless a stick friction is given: the
paper's alpha = 100 pins a line only while evaporation is fast (k_ev above ~1e-4 for its
scene; see `reduced.theory.alpha_pinning_threshold`), and a millimetre drop of water
drying in minutes has k_ev ~ 1e-7, where alpha = 100 lets the "stuck" line creep across
the drop.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import xarray as xr

from . import evaporation, liquids, theory
from .contract import Scene, check_range, ring_table
from .particles import POLYSTYRENE_DENSITY, Particles, particle_rings, rule_text
from .simulate import run_summary, simulate
from .units import format_length, to_fraction, to_kelvin, to_si

#: relative tolerance of the evaporation time solved from a drying time; the drying time
#: itself is computed by the kernel at rtol 1e-10, whose switch locations vary at ~1e-10
DRYING_TIME_RTOL = 1e-9

#: every SI quantity of a drop: name -> (kind, lowest, highest value in SI units). The ranges
#: are wide (from a nanometre drop to a metre one, from gases' viscosity to pitch's) and keep
#: every derived number (V0, tau_re, l_c, the Bond number) a finite float
SI_RANGES = {
    "radius": ("length", 1e-9, 1.0),
    "viscosity": ("viscosity", 1e-6, 1e8),
    "surface_tension": ("surface_tension", 1e-5, 10.0),
    "cutoff_length": ("length", 1e-15, 1.0),
    "evaporation_rate": ("volume_rate", 1e-40, 1.0),
    "drying_time": ("time", 1e-6, 1e9),
    "density": ("density", 1e-3, 1e5),
}

#: the molecular cut-off length unless given (m): a molecular size (the paper leaves epsilon open)
DEFAULT_CUTOFF_LENGTH = 1e-9
#: the temperature of a drop unless given (K): 25 C
DEFAULT_TEMPERATURE = 298.15

#: standard gravity (m/s^2)
STANDARD_GRAVITY = 9.80665
#: density of water at 25 C (kg/m^3): a drop's density unless given (it enters only the gravity check)
WATER_DENSITY = 997.0
#: the relative change of a drop's volume at its contact angle, caused by gravity, above which
#: `PhysicalDrop` warns: reached at R0 = 1.1387 l_c (`_RADIUS_AT_TOLERANCE`)
GRAVITY_TOLERANCE = 0.05
#: R0 / l_c where 1 - `cap_volume_ratio` equals `GRAVITY_TOLERANCE` (solved by bisection; tests check it)
_RADIUS_AT_TOLERANCE = 1.1387467


class GravityWarning(UserWarning):
    """A drop wide enough against its capillary length that gravity flattens it: the model's cap is approximate."""


def cap_volume_ratio(bond: float) -> float:
    """The volume of a thin drop flattened by gravity over the spherical cap's (Eq. 2) at the same angle and radius.

    With gravity, the small-slope Young-Laplace equation gamma (h'' + h'/r) - rho g h = -p
    gives the profile h(r) = A (I0(x) - I0(r / l_c)), x = R / l_c = sqrt(bond), and at
    contact angle theta = -h'(R) its volume is f(x) pi theta R^3 / 4 with
    f = 4 I0(x) / (x I1(x)) - 8 / x^2 = 1 - x^2 / 24 + O(x^4), so that the cap of Eq. 2 is
    the limit bond -> 0. Summed here as one series (the leading terms of the difference
    cancel exactly), without scipy.special; for x > 500 from the expansion of I0 / I1.
    """
    bond = check_range("bond", bond, 0.0)
    x = math.sqrt(bond)
    if x == 0.0:
        return 1.0
    if x > 500.0:  # where the series' terms would approach overflow
        return 4.0 / x * (1.0 + 0.5 / x + 0.375 / x**2 + 0.375 / x**3) - 8.0 / x**2
    # 4 x I0 - 8 I1 = 4 x sum_k (x/2)^2k k / ((k + 1) k!^2), and I1 = (x/2) sum_k (x/2)^2k / (k! (k + 1)!)
    q = bond / 4.0
    term = 1.0  # (x/2)^2k / k!^2
    numerator = denominator = 0.0
    k = 0
    while k < 2 or term > 1e-17 * numerator:
        numerator += term * k / (k + 1)
        denominator += term / (k + 1)
        k += 1
        term *= q / (k * k)
    return 4.0 * x * numerator / (x * x * 0.5 * x * denominator)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PhysicalDrop:
    """A drop in SI units; `scene()` gives the paper's dimensionless scene.

    Exactly one of `evaporation_rate`, `drying_time` and `humidity` must be given. Every
    quantity may be a number in SI units, or a string or pint quantity with units ("1mm",
    "10min"); the liquid's properties may come from its name (`liquid`, `temperature`).

    Parameters
    ----------
    radius : float
        Initial contact radius R0 (m).
    theta_0, theta_e, theta_r : float
        Initial, equilibrium and receding contact angles (rad, or "23deg"); theta_0 is
        theta_e unless given (a drop deposited at its equilibrium angle).
    viscosity : float, optional
        Dynamic viscosity eta (Pa s); from `liquid` unless given.
    surface_tension : float, optional
        Liquid-vapour surface tension gamma (N/m); from `liquid` unless given.
    cutoff_length : float
        Molecular cut-off epsilon (m) of the contact-line dissipation; C = ln(R0/2 eps) - 1.
        The paper leaves it open; a molecular size, `DEFAULT_CUTOFF_LENGTH` = 1 nm, unless
        given (recorded as assumed: ``drop_cutoff_length_source``). The rings depend on C
        and k_ev only through their product (`reduced.fit_rings`).
    evaporation_rate : float, optional
        Initial rate of volume loss |dV/dt(0)| (m^3/s).
    drying_time : float, optional
        Total time the drop takes to dry (s). Since dV/dt ~ R (Eq. 3), this depends on how
        the line moves, so tau_ev = V0/|dV/dt(0)| is solved for (to `DRYING_TIME_RTOL`)
        such that the reduced model's drying time, t_end(k_ev) tau_ev, equals it (a pinned
        drop has t_end = tau_ev). Solved once, at construction.
    humidity : float, optional
        Relative humidity of the still air around a water drop (0 to 1, or "50%"): the
        initial evaporation rate is the diffusion-limited one of `reduced.evaporation`
        at `temperature`.
    alpha : float
        Stick-state friction k_cl (dimensionless); the default ``inf`` pins the line truly.
        A finite alpha below the pinning threshold warns (`reduced.theory.CreepWarning`).
    density : float, optional
        Density of the liquid rho (kg/m^3); the liquid's, or water's (`WATER_DENSITY`),
        unless given. It enters the check that gravity leaves the drop a spherical cap (a
        drop whose volume at its angle gravity changes by more than `GRAVITY_TOLERANCE`
        warns, `GravityWarning`) and the volume fraction of particles given in wt %.
    liquid : str, optional
        A liquid by name (`reduced.liquids`: "water", "ethanol", "water-glycerol:50wt%"):
        density, viscosity and surface tension at `temperature` from CoolProp, each
        recorded with its source; a value given overrides the library's.
    temperature : float, optional
        Temperature (K, or "25C"); 25 C unless given. Used with `liquid` and `humidity`.
    concentration, particle_size, particle_density : optional
        The suspended particles (`reduced.particles.Particles`): volume fraction ("2vol%",
        a number) or mass fraction ("2wt%"), diameter ("100nm"), density (polystyrene's
        unless given). With them, `ring_table` counts a ring visible where its deposit
        makes a particle layer over a resolved width.
    """

    radius: float
    theta_0: float | None = None
    theta_e: float
    theta_r: float
    viscosity: float | None = None
    surface_tension: float | None = None
    cutoff_length: float | None = None
    evaporation_rate: float | None = None
    drying_time: float | None = None
    humidity: float | None = None
    alpha: float = math.inf
    density: float | None = None
    liquid: str | None = None
    temperature: float | None = None
    concentration: object = None
    particle_size: object = None
    particle_density: object = None
    _sources: dict = dataclasses.field(init=False, repr=False, compare=False, default=None)
    _particles: object = dataclasses.field(init=False, repr=False, compare=False, default=None)
    _liquid: object = dataclasses.field(init=False, repr=False, compare=False, default=None)
    _given: dict = dataclasses.field(init=False, repr=False, compare=False, default=None)
    _tau_ev: float = dataclasses.field(init=False, repr=False, compare=False, default=math.nan)

    def __post_init__(self):
        set_ = object.__setattr__
        # the arguments as given, for `replace` (the liquid's values and the derived rate are not arguments)
        set_(self, "_given", {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init})
        for name, (kind, low, high) in SI_RANGES.items():
            value = getattr(self, name)
            if value is not None:
                set_(self, name, to_si(name, value, kind, low=low, high=high))
        if self.theta_0 is None:
            set_(self, "theta_0", self.theta_e)
        for name in ("theta_0", "theta_e", "theta_r"):
            set_(self, name, to_si(name, getattr(self, name), "angle"))
        # the angles and alpha are validated as the scene validates them (C and k_ev aside)
        Scene(theta_0=self.theta_0, theta_e=self.theta_e, theta_r=self.theta_r, alpha=self.alpha)
        set_(self, "alpha", float(self.alpha))
        self._fill_liquid()
        given = [n for n in ("evaporation_rate", "drying_time", "humidity") if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of evaporation_rate (m^3/s), drying_time (s) and humidity (with the temperature);"
                f" got {', '.join(f'{n}={getattr(self, n)!r}' for n in given) or 'none'}"
            )
        if self.humidity is not None:
            set_(self, "humidity", to_fraction("humidity", self.humidity))
            if self._liquid is None:
                raise ValueError("humidity needs the liquid by name (liquid='water') for its vapour pressure")
            rate = evaporation.initial_evaporation_rate(self._liquid, self.radius, self.theta_0, self.humidity)
            _, low, high = SI_RANGES["evaporation_rate"]
            set_(self, "evaporation_rate", to_si("evaporation_rate", rate, "volume_rate", low=low, high=high))
            diffusivity = evaporation.water_vapour_diffusivity(self.temperature)
            self._sources["evaporation_rate"] = (
                f"diffusion-limited evaporation of a sessile cap (Hu & Larson 2002) at humidity {self.humidity:g},"
                f" {self.temperature - 273.15:.4g} C; vapour diffusivity {diffusivity:.3g} m^2/s (Marrero & Mason 1972)"
            )
        if (self.concentration is None) != (self.particle_size is None):
            raise ValueError(
                f"give both concentration and particle_size, or neither; got concentration={self.concentration!r},"
                f" particle_size={self.particle_size!r}"
            )
        if self.concentration is not None:
            particles = Particles(
                concentration=self.concentration,
                size=self.particle_size,
                density=POLYSTYRENE_DENSITY if self.particle_density is None else self.particle_density,
                liquid_density=self.density,
            )
            set_(self, "_particles", particles)
            set_(self, "particle_size", particles.size)
            set_(self, "particle_density", particles.density)
        if self.cutoff_length * 2.0 * math.e >= self.radius:
            raise ValueError(
                f"cutoff_length={self.cutoff_length!r} must be below radius/(2e)="
                f"{self.radius / (2 * math.e):.3g} m so that C = ln(R0/2 eps) - 1 > 0"
            )
        # within the ranges above V0 and l_c are finite; tau_re has theta_e^3, which a tiny angle underflows
        relaxation = self.relaxation_time if self.theta_e**3 > 0.0 else math.inf
        if not 0.0 < relaxation < math.inf:
            raise ValueError(
                f"theta_e={self.theta_e!r} with viscosity={self.viscosity!r} Pa s and surface_tension="
                f"{self.surface_tension!r} N/m gives a relaxation time tau_re={relaxation!r} s, which is not a"
                " usable number; give a larger theta_e"
            )
        tau_ev = self.volume / self.evaporation_rate if self.drying_time is None else self._solve_evaporation_time()
        k_ev = relaxation / tau_ev if 0.0 < tau_ev < math.inf else math.nan
        if not 0.0 < k_ev < math.inf:
            given = (
                f"evaporation_rate={self.evaporation_rate!r} m^3/s"
                if self.drying_time is None
                else f"drying_time={self.drying_time!r} s"
            )
            raise ValueError(
                f"{given} gives tau_ev={tau_ev!r} s and k_ev = tau_re/tau_ev={k_ev!r}, outside the model's range"
                " (0, inf); give a drying time nearer the drop's relaxation time"
                f" {relaxation:.3g} s"
            )
        set_(self, "_tau_ev", tau_ev)
        theory.warn_if_creeping(self.scene(), stacklevel=4)
        flattening = 1.0 - cap_volume_ratio(self.bond_number)
        if flattening > GRAVITY_TOLERANCE:
            warnings.warn(
                f"radius {format_length(self.radius)} is {self.radius / self.capillary_length:.3g} capillary lengths"
                f" (l_c = sqrt(gamma/(rho g)) = {format_length(self.capillary_length)}, Bond number"
                f" {self.bond_number:.3g}): gravity flattens the drop, whose volume at a given contact angle is"
                f" {100 * flattening:.2g} % below the spherical cap's (Eq. 2) the model assumes; its results are"
                f" approximate (the cap holds within {100 * GRAVITY_TOLERANCE:g} % up to R0 ="
                f" {format_length(_RADIUS_AT_TOLERANCE * self.capillary_length)})",
                GravityWarning,
                stacklevel=3,
            )

    def _fill_liquid(self) -> None:
        """Density, viscosity and surface tension from the liquid's name where not given; their sources."""
        set_ = object.__setattr__
        sources = {}
        liquid = None
        if self.temperature is not None or self.liquid is not None or self.humidity is not None:
            set_(
                self,
                "temperature",
                to_kelvin("temperature", DEFAULT_TEMPERATURE if self.temperature is None else self.temperature),
            )
        if self.liquid is not None:
            liquid = liquids.liquid_properties(self.liquid, self.temperature)
            set_(self, "liquid", liquid.name)
        for name in ("density", "viscosity", "surface_tension"):
            if getattr(self, name) is not None:
                sources[name] = "given"
                continue
            value = math.nan if liquid is None else getattr(liquid, name)
            if math.isfinite(value):
                set_(self, name, value)
                sources[name] = liquid.sources[name]
            elif name == "density":
                set_(self, name, WATER_DENSITY)
                sources[name] = "water's at 25 C (the default; used for gravity and wt %)"
            elif liquid is not None:
                raise ValueError(f"liquid={liquid.name!r}: the library has no {name.replace('_', ' ')}; give {name}")
            else:
                raise ValueError(f"give {name} (or the liquid by name, liquid='water')")
        if self.cutoff_length is None:
            set_(self, "cutoff_length", DEFAULT_CUTOFF_LENGTH)
            sources["cutoff_length"] = "assumed: 1 nm, a molecular size (the paper leaves it open)"
        else:
            sources["cutoff_length"] = "given"
        set_(self, "_sources", sources)
        set_(self, "_liquid", liquid)

    def _solve_evaporation_time(self) -> float:
        # imported here: scipy.optimize costs ~0.3 s of ``import reduced``, and only a drop
        # given by its drying time needs it
        from scipy.optimize import brentq

        # tau_ev T(k_ev) = drying_time with k_ev = tau_re / tau_ev and T the model's
        # dimensionless drying time, T >= 1 (the line never grows, dV/dt = -R): solved in
        # ln tau_ev by Brent's method on a bracket that T in [1, 1e3] always holds
        target = math.log(self.drying_time)

        def mismatch(log_tau):
            scene = self._scene_for(self.relaxation_time / math.exp(log_tau))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", theory.CreepWarning)  # warned once, for the result
                summary = run_summary(scene)
            if not summary["outcome"].succeeded:
                raise ValueError(
                    f"drying_time={self.drying_time!r} s: the model cannot dry this drop at k_ev={scene.k_ev:.3g}"
                    f" ({summary['outcome_message']})"
                )
            return log_tau + math.log(summary["drying_time"]) - target

        low, high = target - math.log(1e3), target
        at_high = mismatch(high)
        if at_high == 0.0:
            return self.drying_time
        if mismatch(low) * at_high > 0.0:  # never seen (T stays in [1, 1e3]); said in our words if it were
            raise ValueError(
                f"drying_time={self.drying_time!r} s: no evaporation time in [{math.exp(low):.3g},"
                f" {math.exp(high):.3g}] s dries this drop in that time"
            )
        log_tau = brentq(mismatch, low, high, xtol=1e-14, rtol=DRYING_TIME_RTOL / 4)
        return math.exp(log_tau)

    @property
    def volume(self) -> float:
        """Initial volume V0 = pi theta_0 R0^3 / 4 (m^3), Eq. 2."""
        return math.pi * self.theta_0 * self.radius**3 / 4.0

    @property
    def capillary_length(self) -> float:
        """l_c = sqrt(gamma / (rho g)) (m): the size above which gravity flattens a drop."""
        return math.sqrt(self.surface_tension / (self.density * STANDARD_GRAVITY))

    @property
    def bond_number(self) -> float:
        """(R0 / l_c)^2 = rho g R0^2 / gamma (dimensionless): gravity against surface tension."""
        return (self.radius / self.capillary_length) ** 2

    @property
    def evaporation_time(self) -> float:
        """tau_ev = V0 / |dV/dt(0)| (s)."""
        return self._tau_ev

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

    def scales(self) -> dict:
        """The units of the paper in SI: R0 (m), V0 (m^3), tau_ev and tau_re (s)."""
        return {
            "R0_m": self.radius,
            "V0_m3": self.volume,
            "tau_ev_s": self.evaporation_time,
            "tau_re_s": self.relaxation_time,
        }

    def replace(self, **changes) -> PhysicalDrop:
        """The same drop as given, with `changes`: a property the liquid gave follows the liquid,
        unlike ``dataclasses.replace``, which would pass it on as given."""
        return PhysicalDrop(**{**self._given, **changes})

    @property
    def particles(self) -> Particles | None:
        """The suspended particles, or None."""
        return self._particles

    @property
    def sources(self) -> dict:
        """Where each property came from: "given", the library's correlation, or an assumption."""
        return dict(self._sources)

    def as_attrs(self) -> dict:
        """The drop, where its properties came from, and its scales as netCDF-safe attributes
        (``drop_*``, ``drop_*_source``, ``liquid_*``, ``scale_*``)."""
        drop = {f"drop_{f.name}": getattr(self, f.name) for f in dataclasses.fields(self) if f.repr}
        drop = {k: v if isinstance(v, (int, float, str)) else str(v) for k, v in drop.items() if v is not None}
        drop.update({f"drop_{name}_source": source for name, source in self._sources.items()})
        if self._liquid is not None:
            drop.update(self._liquid.as_attrs())
        if self.humidity is not None:
            drop["evaporation_flux_note"] = (
                "the model spreads the flux evenly, J = -dV/dt / (pi R^2), with dV/dt ~ R (Eq. 3); diffusion gives"
                f" J ~ (1 - r^2/R^2)^-{evaporation.edge_exponent(self.theta_0):.3g}, strongest at the line, and"
                f" an angle factor 0.27 theta^2 + 1.30 that falls by up to"
                f" {100 * (1 - 1.30 / evaporation.angle_factor(self.theta_0)):.2g} % as the angle does"
            )
        return {**drop, **{f"scale_{k}": v for k, v in self.scales().items()}}

    def ring_table(self, ds: xr.Dataset) -> xr.Dataset:
        """`reduced.ring_table` of a run of this drop, with the particles' rule where particles are given
        (`reduced.particles.particle_rings`); ``ring_rule`` states the rule in use."""
        rings = ring_table(ds)
        if self._particles is None:
            return rings.assign_attrs(ring_rule=rule_text(rings))
        return particle_rings(rings, self._particles, self.radius, self.volume)

    def simulate(self, numerics=None, **options) -> xr.Dataset:
        """`reduced.simulate` of this drop's scene, with the drop and its scales in the attributes."""
        ds = simulate(self.scene(), numerics, **options)
        return ds.assign_attrs(self.as_attrs())

    def summary(self) -> dict:
        """The derived quantities by name, each as (value, units)."""
        return {
            "volume": (self.volume, "m^3"),
            "evaporation_time": (self.evaporation_time, "s"),
            "relaxation_time": (self.relaxation_time, "s"),
            "initial_evaporation_rate": (self.volume / self.evaporation_time, "m^3/s"),
            "k_ev": (self.k_ev, "1"),
            "C": (self.C, "1"),
            "alpha_pinning_threshold": (theory.CREEP_FACTOR * theory.alpha_pinning_threshold(self.scene()), "1"),
            "capillary_length": (self.capillary_length, "m"),
            "bond_number": (self.bond_number, "1"),
            "cap_volume_ratio": (cap_volume_ratio(self.bond_number), "1"),
        }


#: the paper's units and their SI equivalents: unit -> (SI unit, the scales that make it)
_SI_UNITS = {
    "R0": ("m", {"R0_m": 1}),
    "V0": ("m^3", {"V0_m3": 1}),
    "tau_ev": ("s", {"tau_ev_s": 1}),
    "1/R0^2": ("1/m^2", {"R0_m": -2}),
    "R0^-2": ("1/m^2", {"R0_m": -2}),
    "R0/tau_ev": ("m/s", {"R0_m": 1, "tau_ev_s": -1}),
}


def _si_long_name(text: str) -> str:
    """A long name without the paper's units ("contact-line radius R/R0" -> "... R")."""
    for paper, si in (("R/R0", "R"), ("V/V0", "V"), ("H/R0", "H"), (" in units of tau_ev = V0/|dV/dt(0)|", "")):
        text = text.replace(paper, si)
    return text


def to_physical(ds, scales: dict | None = None):
    """The same Dataset or DataArray in SI units (m, m^3, s), with ``units`` attributes.

    Every variable and coordinate whose ``units`` is a unit of the paper (R0, V0, tau_ev and
    their combinations) is converted; dimensionless ones are kept. The scales come from the
    attributes of a drop's run (`PhysicalDrop.simulate`), or are given as `scales` (the keys
    of `PhysicalDrop.scales`).
    """
    if not isinstance(ds, (xr.Dataset, xr.DataArray)):
        raise ValueError(f"ds must be an xarray Dataset or DataArray, got {type(ds).__name__}")
    if scales is None:
        scales = {k[len("scale_") :]: v for k, v in ds.attrs.items() if k.startswith("scale_")}
    missing = sorted({"R0_m", "V0_m3", "tau_ev_s"} - set(scales))
    if missing:
        raise ValueError(
            f"ds has no scales {missing}: run the drop with PhysicalDrop.simulate, or give scales=drop.scales()"
        )
    out = ds.copy()
    variables = out.variables if isinstance(out, xr.Dataset) else {out.name: out.variable, **out.coords.variables}
    for variable in variables.values():
        unit = variable.attrs.get("units")
        if unit not in _SI_UNITS:
            continue
        si_unit, powers = _SI_UNITS[unit]
        factor = math.prod(scales[name] ** power for name, power in powers.items())
        variable.values = np.asarray(variable.values, dtype=float) * factor
        variable.attrs["units"] = si_unit
        if "long_name" in variable.attrs:
            variable.attrs["long_name"] = _si_long_name(variable.attrs["long_name"])
    if isinstance(out, xr.Dataset):  # a DataArray's own "units" is its variable's
        out.attrs["units"] = "SI: lengths in m, volumes in m^3, times in s"
    return out
