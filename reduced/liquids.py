"""Liquids by name: density, viscosity, surface tension and vapour pressure at a temperature, from CoolProp.

`liquid_properties("water", 298.15)` gives the properties a `reduced.PhysicalDrop` needs, each
with the correlation it comes from, from CoolProp (Bell et al., Ind. Eng. Chem. Res. 53, 2498
(2014)), the open reference library of the thermophysical properties of fluids: for water the
IAPWS formulations (IAPWS-95 for density and vapour pressure, Huber et al. 2009 for viscosity,
the IAPWS surface tension of Mulero et al. 2012), for ethanol Schroeder et al. 2014, Kiselev et
al. 2005 and Mulero et al. 2012; for water-glycerol mixtures (``"water-glycerol:50wt%"``, up to
60 % glycerol by mass) its incompressible-liquid fit "MGL" of Melinder's tables, which gives
density and viscosity only (no surface tension: give it yourself).

CoolProp is an optional dependency (``pip install "multiring[liquids]"``, a binary wheel), imported
when a liquid is first asked for.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re

from .units import to_fraction

#: the liquids by name: name -> (CoolProp fluid, what the library has for it)
LIQUIDS = {
    "water": "Water",
    "ethanol": "Ethanol",
    "water-glycerol": "INCOMP::MGL",
}
#: the pressure the properties are taken at (Pa): a drop in a room
ATMOSPHERIC_PRESSURE = 101325.0
#: the largest glycerol mass fraction of CoolProp's water-glycerol fit
MAX_GLYCEROL_FRACTION = 0.6


class LiquidLibraryMissing(ImportError):
    """The property library (CoolProp) is not installed."""


@functools.lru_cache(maxsize=1)
def coolprop():
    """CoolProp's ``PropsSI`` module, or a `LiquidLibraryMissing` that says how to install it."""
    try:
        import CoolProp.CoolProp as CP  # imported here: an optional dependency, see the module docstring
    except ImportError:
        raise LiquidLibraryMissing(
            'a liquid by name needs the property library CoolProp: pip install "multiring[liquids]"'
            " (or pip install CoolProp); or give viscosity, surface_tension and density yourself"
        ) from None
    return CP


@dataclasses.dataclass(frozen=True, kw_only=True)
class LiquidProperties:
    """A liquid's properties at one temperature (SI units), each with its source.

    ``surface_tension`` and ``saturation_pressure`` are NaN where the library has none
    (water-glycerol); ``sources`` maps each property to the correlation it comes from.
    """

    name: str
    temperature: float
    density: float
    viscosity: float
    surface_tension: float
    saturation_pressure: float
    molar_mass: float
    sources: dict

    def as_attrs(self, prefix: str = "liquid_") -> dict:
        """netCDF-safe attributes: every value, and one source string per property."""
        attrs = {f"{prefix}name": self.name, f"{prefix}temperature_K": self.temperature}
        for name in ("density", "viscosity", "surface_tension", "saturation_pressure"):
            value = getattr(self, name)
            if math.isfinite(value):
                attrs[f"{prefix}{name}"] = value
                attrs[f"{prefix}{name}_source"] = self.sources[name]
        return attrs


_MIXTURE = re.compile(r"^water-glycerol(?::(?P<fraction>.+))?$")


def _parse(name: str):
    """(library key, CoolProp fluid, glycerol mass fraction or None) of a liquid's name."""
    if not isinstance(name, str):
        raise TypeError(f"liquid={name!r} must be a name, one of {sorted(LIQUIDS)}")
    text = name.strip().lower()
    if text in ("water", "ethanol"):
        return text, LIQUIDS[text], None
    match = _MIXTURE.match(text.replace(" ", ""))
    if match is None:
        raise ValueError(
            f"liquid={name!r} is not known; the liquids are water, ethanol and water-glycerol:FRACTION"
            " (glycerol by mass, e.g. water-glycerol:50wt%)"
        )
    if match["fraction"] is None:
        raise ValueError(f"liquid={name!r}: give the glycerol mass fraction, e.g. water-glycerol:50wt%")
    fraction = to_fraction(f"liquid={name!r}", match["fraction"])
    if not 0.0 <= fraction <= MAX_GLYCEROL_FRACTION:
        raise ValueError(
            f"liquid={name!r}: glycerol mass fraction {fraction:g} is outside the library's range"
            f" [0, {MAX_GLYCEROL_FRACTION:g}]"
        )
    return "water-glycerol", LIQUIDS["water-glycerol"], fraction


def liquid_properties(name: str, temperature: float) -> LiquidProperties:
    """The properties of liquid `name` at `temperature` (K) and atmospheric pressure, from CoolProp.

    A temperature at which the liquid is not a liquid at 1 atm (or outside the library's
    fit, for water-glycerol) is a ValueError that gives the range.
    """
    key, fluid, fraction = _parse(name)
    temperature = float(temperature)
    CP = coolprop()
    version = CP.get_global_param_string("version")
    if fraction is None:
        low = CP.PropsSI("Ttriple", fluid)
        high = CP.PropsSI("T", "P", ATMOSPHERIC_PRESSURE, "Q", 0, fluid)  # the boiling point at 1 atm
    else:
        low, high = CP.PropsSI("Tmin", fluid), CP.PropsSI("Tmax", fluid)
    if not low < temperature < high:  # NaN fails too
        raise ValueError(
            f"temperature={temperature!r} K ({temperature - 273.15:.4g} C) is outside the range where {name} is"
            f" a liquid at 1 atm in the library: ({low:.5g}, {high:.5g}) K"
            f" = ({low - 273.15:.4g}, {high - 273.15:.4g}) C"
        )
    if fraction is None:

        def prop(output, *state):
            return CP.PropsSI(output, *state, fluid)

        state = ("T", temperature, "P", ATMOSPHERIC_PRESSURE)
        saturated = ("T", temperature, "Q", 0)
        refs = {kind: CP.get_fluid_param_string(fluid, f"BibTeX-{kind}") for kind in ("EOS", "VISCOSITY")}
        refs["SURFACE_TENSION"] = CP.get_fluid_param_string(fluid, "BibTeX-SURFACE_TENSION")
        values = {
            "density": prop("D", *state),
            "viscosity": prop("V", *state),
            "surface_tension": prop("I", *saturated),
            "saturation_pressure": prop("P", *saturated),
        }
        sources = {
            "density": f"CoolProp {version}, {fluid} equation of state ({refs['EOS']})",
            "viscosity": f"CoolProp {version}, {fluid} viscosity ({refs['VISCOSITY']})",
            "surface_tension": f"CoolProp {version}, {fluid} surface tension ({refs['SURFACE_TENSION']})",
            "saturation_pressure": f"CoolProp {version}, {fluid} equation of state ({refs['EOS']})",
        }
        molar_mass = CP.PropsSI("M", fluid)
    else:
        mixture = f"{fluid}[{fraction:.6g}]"
        state = ("T", temperature, "P", ATMOSPHERIC_PRESSURE)
        values = {
            "density": CP.PropsSI("D", *state, mixture),
            "viscosity": CP.PropsSI("V", *state, mixture),
            "surface_tension": math.nan,
            # the water of the mixture evaporates: its vapour pressure, lowered by Raoult's law
            "saturation_pressure": math.nan,
        }
        where = f"CoolProp {version}, incompressible fit MGL (aqueous glycerol, Melinder 2010) at {fraction:g} by mass"
        sources = {"density": where, "viscosity": where, "surface_tension": "", "saturation_pressure": ""}
        molar_mass = CP.PropsSI("M", "Water")
    label = key if fraction is None else f"water-glycerol:{100 * fraction:g}wt%"
    return LiquidProperties(name=label, temperature=temperature, molar_mass=molar_mass, sources=sources, **values)
