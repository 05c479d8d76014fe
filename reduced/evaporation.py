"""How fast a sessile drop dries in still air: diffusion-limited evaporation of a spherical cap.

The vapour leaves the drop by diffusion into still air (Picknett & Bexon 1977; Deegan et al.
2000; Hu & Larson, J. Phys. Chem. B 106, 1334 (2002); Popov, Phys. Rev. E 71, 036313 (2005)).
For a cap of contact radius R and angle theta, Hu & Larson's fit of the exact solution gives
the rate of mass loss

.. math::

    \\dot m = -\\pi R D c_s (1 - H) (0.27 \\theta^2 + 1.30),

within 2 % of Popov's exact integral for 0 < theta < pi/2, with D the vapour's diffusivity in
air, c_s = p_s M / (R_g T) the saturated vapour concentration at the surface and H the
relative humidity far away. `initial_evaporation_rate` gives |dV/dt(0)| = |m'| / rho at
(R0, theta_0), the rate `reduced.PhysicalDrop` takes.

Two differences from the paper's model, stated where a result uses this (attrs
``evaporation_*``): the paper takes dV/dt = dV/dt(0) R/R0 (its Eq. 3), which is this rate
with the angle factor 0.27 theta^2 + 1.30 held at its initial value (at theta = 0.61 rad,
35 degrees, it is 7.8 % above its theta -> 0 limit); and it spreads the flux evenly over
the surface, J = -dV/dt / (pi R^2), where diffusion gives J(r) ~ (1 - r^2/R^2)^(-lambda)
with lambda = 1/2 - theta/pi, strongest at the contact line (Deegan et al. 2000).

Water only: the humidity is water's, and the diffusivity of water vapour in air is Marrero &
Mason's fit, J. Phys. Chem. Ref. Data 1, 3 (1972): D = 1.87e-10 T^2.072 / (p / 1 atm) m^2/s,
for 280 K < T < 450 K (2.5e-5 m^2/s at 25 C).
"""

from __future__ import annotations

import math

from .contract import check_range
from .liquids import ATMOSPHERIC_PRESSURE, LiquidProperties

#: the gas constant (J/(mol K)), CODATA 2018 (exact)
GAS_CONSTANT = 8.314462618
#: where Marrero & Mason's fit of the water-air diffusivity holds (K)
DIFFUSIVITY_RANGE = (280.0, 450.0)


def water_vapour_diffusivity(temperature: float, pressure: float = ATMOSPHERIC_PRESSURE) -> float:
    """D of water vapour in air (m^2/s), Marrero & Mason (1972), for 280 K < T < 450 K."""
    low, high = DIFFUSIVITY_RANGE
    temperature = check_range("temperature", temperature, low, high)
    pressure = check_range("pressure", pressure, 0.0, low_open=True)
    return 1.87e-10 * temperature**2.072 / (pressure / ATMOSPHERIC_PRESSURE)


def angle_factor(theta: float) -> float:
    """Hu & Larson's 0.27 theta^2 + 1.30 (dimensionless), for 0 < theta < pi/2."""
    theta = check_range("theta", theta, 0.0, math.pi / 2, low_open=True, high_open=True)
    return 0.27 * theta**2 + 1.30


def initial_evaporation_rate(liquid: LiquidProperties, radius: float, theta_0: float, humidity: float) -> float:
    """|dV/dt(0)| (m^3/s) of a drop of `liquid` (water) of contact radius `radius` (m) and angle
    `theta_0` (rad) in still air of relative humidity `humidity` (0 to 1), at the liquid's temperature."""
    if liquid.name != "water":
        raise ValueError(
            f"liquid={liquid.name!r}: the drying time from the humidity is computed for water only (the humidity is"
            " water's); give drying_time or evaporation_rate"
        )
    humidity = check_range("humidity", humidity, 0.0, 1.0, high_open=True)
    diffusivity = water_vapour_diffusivity(liquid.temperature)
    saturated = liquid.saturation_pressure * liquid.molar_mass / (GAS_CONSTANT * liquid.temperature)
    mass_rate = math.pi * radius * diffusivity * saturated * (1.0 - humidity) * angle_factor(theta_0)
    return mass_rate / liquid.density


def edge_exponent(theta: float) -> float:
    """lambda = 1/2 - theta/pi of the diffusion-limited flux J ~ (1 - r^2/R^2)^(-lambda) (Deegan et al. 2000)."""
    return 0.5 - theta / math.pi
