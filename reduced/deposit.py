"""The deposit left on the substrate (Eqs. 11-13), in closed form.

Eq. 12 integrates exactly. Solute moves with v = r (dR/dt / R - dV/dt / 4V) (Eq. 11), so
d ln(r/R) / dt = -(1/4) d ln V / dt and a particle that starts at r0 (in units of R0) keeps

    r(t) / R(t) = r0 (V(t) / V0)^(-1/4).

It reaches the contact line when V/V0 = r0^4 and is left there, at radius R(V = r0^4).
The initial solute lies as h(r0, 0) = H0 (1 - r0^2), so the fraction of it that started
inside r0 is 2 r0^2 - r0^4, and the fraction still in the drop at volume V is
2 sqrt(V) - V. Because R(V) never increases as V falls, the solute deposited inside a
radius r is the solute deposited after the volume fell to V*(r) = sup{V : R(V) <= r}:

    F(r) = 2 sqrt(V*) - V*.

The density follows from F alone: mu = F'(r) / (2 pi r) with  integral mu 2 pi r dr = 1.
A pinned stick phase (alpha = inf) is a jump of F, a ring of finite mass on a line. The
last solute_tol of the solute, still in the drop when the run ends at radius R_end, is
laid down uniformly on the disc r < R_end, so F(0) = 0 and F(inf) = 1 exactly.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import kernel
from .contract import Scene, check_radii
from .contract.profile import profile_from_annulus_means
from .simulate import inversion_columns


def cumulative_deposit(ds: xr.Dataset, radii) -> np.ndarray:
    """Fraction of the initial solute deposited inside each radius (units of R0)."""
    columns = inversion_columns(ds)
    radii = check_radii(radii)
    return kernel.fractions(*columns, radii.ravel()).reshape(radii.shape)


def deposit_profile(ds: xr.Dataset, edges) -> xr.DataArray:
    """Mean deposit density mu on the annuli between the bin edges (radii in units of R0).

    The density is normalised so that its integral over the substrate is the initial solute
    mass: ``sum(mu * pi * (edges[1:]**2 - edges[:-1]**2))`` is the fraction deposited
    between the first and last edge (1 when they span [0, 1]). Annulus means stay finite
    where a pinned line leaves a ring of zero width.

    Returns a DataArray over ``r`` with coordinates ``radius`` (annulus midpoints),
    ``r_edge_low`` and ``r_edge_high``.
    """
    columns = inversion_columns(ds)
    rho = columns[1]

    def annulus_means(radii):
        # the edges as profile_from_annulus_means validated them: an increasing 1-D float array
        return kernel.annulus_means(*columns, radii, kernel.log_radii(radii, rho))

    return profile_from_annulus_means(annulus_means, edges)


def track_particles(
    ds: xr.Dataset, n_particles: int = 20_000, final_volume: float = 1e-9
) -> tuple[np.ndarray, np.ndarray]:
    """Deposit radii and masses of tracer particles followed through the flow in time.

    An independent check of the closed form: within each stick or slip phase of the run
    (its states and switching times taken from `ds`), the drop (Eqs. 3, 9) and the
    particles (Eq. 12) are integrated in time t by scipy's DOP853, and each particle is left
    where it meets the line. Eq. 11's velocity is linear in r, so every particle obeys
    d ln(r/R) / dt = R / 4V and meets the line when I(t) = int R / 4V dt reaches -ln r0.
    The particles start at the midpoints of n_particles annuli of equal width and carry the
    exact annulus masses. Time is singular as V -> 0 (the reason the model itself is solved
    in ln V), so tracking stops at `final_volume` and the particles still in the drop are
    put at the radius reached there.

    Returns (deposit_radius, mass) with mass summing to 1.
    """
    # imported here: scipy.integrate takes ~0.5 s to import, and only this check needs it
    from scipy.integrate import solve_ivp

    scene = Scene.from_attrs(ds.attrs)
    var = ds.variables
    state = var["state"].values
    time = var["time"].values
    radius = var["contact_radius"].values
    volume = var["volume"].values
    edges = np.linspace(0.0, 1.0, n_particles + 1)
    mass = np.diff(2 * edges**2 - edges**4)
    targets = -np.log(0.5 * (edges[1:] + edges[:-1]))  # I at which each particle meets the line
    deposit_radius = np.full(n_particles, np.nan)
    a_cap = scene.capillary_speed

    def rhs(t, y, k_cl):
        v, r, _ = y
        theta = scene.theta_0 * v / r**3
        drdt = (-(r * r) / (4.0 * v) + a_cap * theta * (theta**2 - scene.theta_e**2)) / (1.0 + k_cl)
        return [-r, drdt, r / (4.0 * v)]

    def reach_final_volume(t, y, k_cl):
        return y[0] - final_volume

    reach_final_volume.terminal = True
    acc = 0.0
    y = [volume[0], radius[0], 0.0]
    for a, b in _phases(time):
        k_cl = scene.friction_law.k_cl(int(state[a]), scene.alpha)
        if np.isinf(k_cl):  # pinned: R fixed, V falls linearly
            k_cl = 1e300
        y = [volume[a], radius[a], acc]
        last = b == time.size - 1
        sol = solve_ivp(
            rhs,
            (time[a], np.inf if last else time[b]),
            y,
            method="DOP853",
            rtol=1e-11,
            atol=1e-14,
            args=(k_cl,),
            dense_output=True,
            events=reach_final_volume,
        )
        acc = sol.y[2, -1]
        _land(sol, targets, deposit_radius)
        if sol.status == 1:
            break
    deposit_radius[np.isnan(deposit_radius)] = sol.y[1, -1]
    return deposit_radius, mass


def _phases(time: np.ndarray):
    """(first, last) sample of each phase: the runs of equal state between the duplicated switching samples."""
    starts = np.concatenate([[0], np.flatnonzero(np.diff(time) <= 0) + 1])
    stops = np.concatenate([starts[1:] - 1, [time.size - 1]])
    return zip(starts, stops)


def _land(sol, targets: np.ndarray, deposit_radius: np.ndarray) -> None:
    """Put the particles that meet the line during a phase's solution where the line is then.

    A particle meets the line when I(t) = int R / 4V dt reaches its target; I(t) is
    bisected on the dense output for all of them at once.
    """
    todo = np.flatnonzero(np.isnan(deposit_radius) & (targets <= sol.y[2, -1]))
    if not todo.size:
        return
    lo = np.full(todo.size, sol.t[0])
    hi = np.full(todo.size, sol.t[-1])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = sol.sol(mid)[2] < targets[todo]
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    deposit_radius[todo] = sol.sol(0.5 * (lo + hi))[1]
