"""Particles decide what is a ring: the coverage a ring's deposit makes, and the optical resolution.

A stick phase deposits a fraction f of the solute on a band at radius r. With particles of
diameter d at volume fraction phi in a drop of volume V0, that band holds a solid volume
f phi V0; spread over the band's area 2 pi r w, it covers the substrate with

    coverage = f phi V0 / (2 pi r w h_1),   h_1 = pi d / (3 sqrt 3) = 0.605 d,

layers of particles, h_1 being the solid volume per area of one hexagonally packed layer of
spheres. A ring is visible where it makes at least `MIN_COVERAGE` (one layer) over a width
w = max(band, resolution) that a microscope resolves (`OPTICAL_RESOLUTION`, 2 um, a 10x
objective), lies at least the resolution inside the previous visible ring, stands out from
the next (the rule of `reduced.contract.visible_rings`, whose minimal solute fraction the
coverage replaces), and is no smaller than a particle (r >= d). R_S below the particle size
is reported as such, not as a radius.

Without particles the ring table's own rule holds (a minimal solute fraction, see
`reduced.contract.rings`), and the results say so.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

from .contract import check_range, innermost_ring, visible_rings
from .units import format_length, to_fraction, to_si

#: solid volume per area of one hexagonal layer of spheres, in units of their diameter
MONOLAYER_THICKNESS = math.pi / (3.0 * math.sqrt(3.0))
#: the coverage (particle layers) that makes a ring visible
MIN_COVERAGE = 1.0
#: what an optical micrograph resolves (m): a 10x objective
OPTICAL_RESOLUTION = 2e-6
#: the particles' density unless given (kg/m^3): polystyrene, the usual colloid of drying experiments
POLYSTYRENE_DENSITY = 1050.0


@dataclasses.dataclass(frozen=True, kw_only=True)
class Particles:
    """The particles of a suspension: concentration, size and density (SI units, or with units).

    Parameters
    ----------
    concentration : float or str
        Volume fraction (a number in [0, 1], or "2vol%"), or mass fraction with "wt%" ("2wt%"),
        converted with `density` and the liquid's density.
    size : float or str
        Particle diameter d (m, or "100nm").
    density : float or str
        Particle density (kg/m^3); polystyrene's 1050 kg/m^3 unless given.
    liquid_density : float
        Density of the liquid (kg/m^3), for a mass fraction.
    """

    concentration: object
    size: object
    density: object = POLYSTYRENE_DENSITY
    liquid_density: float = 997.0
    volume_fraction: float = dataclasses.field(init=False, default=math.nan)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "size", to_si("particle_size", self.size, "length", low=1e-10, high=1e-3))
        set_(self, "density", to_si("particle_density", self.density, "density", low=1.0, high=3e4))
        fraction = to_fraction("concentration", self.concentration)
        if isinstance(self.concentration, str) and self.concentration.strip().lower().endswith("wt%"):
            w = fraction  # a mass fraction: the volume fraction from both densities
            fraction = (w / self.density) / (w / self.density + (1.0 - w) / self.liquid_density)
        set_(self, "volume_fraction", check_range("concentration", fraction, 0.0, 1.0, low_open=True))

    def as_attrs(self, prefix: str = "particle_") -> dict:
        """netCDF-safe attributes."""
        return {
            f"{prefix}volume_fraction": self.volume_fraction,
            f"{prefix}size_m": self.size,
            f"{prefix}density": self.density,
            f"{prefix}concentration_given": str(self.concentration),
        }


def rule_text(rings: xr.Dataset) -> str:
    """The visible-ring rule a ring table used, in one sentence."""
    if "particle_size_m" in rings.attrs:
        return (
            f"visible: at least {rings.attrs['ring_min_coverage']:g} particle layer over the ring's width (at least"
            f" {format_length(rings.attrs['ring_resolution_m'])}), {format_length(rings.attrs['ring_resolution_m'])}"
            f" apart (optical resolution), no smaller than a particle ({format_length(rings.attrs['particle_size_m'])})"
        )
    return (
        f"visible: at least {rings.attrs['ring_min_solute']:g} of the solute and {rings.attrs['ring_resolution_R0']:g}"
        " R0 apart (no particles given: their concentration and size would decide it)"
    )


def particle_rings(
    rings: xr.Dataset,
    particles: Particles,
    radius: float,
    volume: float,
    *,
    resolution: float = OPTICAL_RESOLUTION,
    min_coverage: float = MIN_COVERAGE,
) -> xr.Dataset:
    """The ring table `rings` with the visible rings decided by `particles` (see the module docstring).

    `radius` (m) and `volume` (m^3) are the drop's R0 and V0; `resolution` (m) the optical
    resolution. Adds ``coverage`` (particle layers of each stick phase's deposit) and the
    attributes ``ring_rule``, ``particle_*`` and ``innermost_ring_below_particle_size``;
    ``visible``, ``ring_count`` and ``innermost_ring_radius`` follow the particle rule.
    """
    resolution = check_range("resolution", resolution, 0.0, low_open=True)
    min_coverage = check_range("min_coverage", min_coverage, 0.0, low_open=True)
    pin = rings["radius_pin"].values
    depin = rings["radius_depin"].values
    solute = rings["solute_fraction"].values
    width = np.maximum((pin - depin) * radius, resolution)
    with np.errstate(divide="ignore", invalid="ignore"):
        coverage = (
            solute
            * particles.volume_fraction
            * volume
            / (2.0 * math.pi * pin * radius * width * MONOLAYER_THICKNESS * particles.size)
        )
    coverage = np.where(pin * radius >= particles.size, coverage, 0.0)
    resolution_r0 = min(resolution / radius, 1.0)
    # the rule's minimal solute fraction becomes the coverage: "solute" 1 where the coverage is reached
    reached = np.minimum(np.nan_to_num(coverage / min_coverage), 1.0)
    visible = visible_rings(pin, depin, reached, min_solute=1.0, resolution=resolution_r0)
    accumulation = float(rings.attrs.get("accumulation_radius", math.nan))
    r_s = innermost_ring(pin, visible, accumulation, resolution=resolution_r0)
    out = rings.assign(  # one assignment: each of xarray's costs ~2 ms on a ring table
        coverage=("ring", coverage, {"units": "1", "long_name": "particle layers the stick phase's deposit makes"}),
        visible=("ring", visible.astype(np.int8), rings["visible"].attrs),
        ring_count=((), int(visible.sum()), rings["ring_count"].attrs),
        innermost_ring_radius=((), r_s, rings["innermost_ring_radius"].attrs),
    )
    out.attrs.update(particles.as_attrs())
    out.attrs.update(
        ring_min_coverage=min_coverage,
        ring_resolution_m=resolution,
        ring_resolution_R0=resolution_r0,
        innermost_ring_below_resolution=int(r_s < resolution_r0),
        innermost_ring_below_particle_size=int(r_s * radius < particles.size),
    )
    out.attrs["ring_rule"] = rule_text(out)
    return out
