"""Phase diagrams of a sweep: ring count over two axes, and how it meets Eq. 17.

Eq. 17 predicts a second ring when d theta/dt >= 0 at the first depinning, taken at
R = R0: k_ev <= `theory.critical_k_ev`. Its assumption is that the line does not move
during the first stick phase. With a finite stick friction alpha it creeps inwards, at a
speed 1/(1 + alpha) of a free line's, for as long as the stick phase lasts; when it
depins at R_d < R0 the condition for pinning again becomes R_d >= g(theta_R) (Eq. 19)
instead of R0 >= g(theta_R), so the simulated boundary lies below Eq. 17's, by a relative
amount proportional to 1/alpha. `simulated_critical_k_ev` finds it by bisection; for the
default scene (theta_e = theta_0 = 0.4, C = 10) the ratio to Eq. 17 is

    theta_R/theta_e     0.02   0.05   0.1     0.3     0.5     0.9
    alpha = 100         -      0.89   0.973   0.995   0.998   0.9997
    alpha = 1000        0.94   0.991  0.997   0.9995  0.9998  1.0000
    alpha = inf         1      1      1       1       1       1

("-": no second ring at any k_ev down to 1e-4 of Eq. 17's value). For theta_R << theta_e
the first stick phase is long (theta falls all the way from theta_e) and the creep wins.
A 200 x 200 map (log-spaced k_ev, 4.6 % a step) therefore agrees with Eq. 17 within the
grid spacing for theta_R/theta_e >~ 0.06 at alpha = 100, and everywhere at alpha = inf.
`boundary_disagreement` lists the points beyond the grid spacing and checks the creep
explanation with a full run of each; the phase diagram (`reduced.plotting.plot_phase_diagram`)
circles them.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import theory
from .contract import STATE_STICK, Scene, succeeded
from .simulate import run_summary, simulate
from .sweeps.grid import resolve_derived

#: halvings of `simulated_critical_k_ev`'s bracket at most: from its width (ln 1e5) to the
#: spacing of float64 numbers near ln k_ev takes about 55
MAX_BISECTIONS = 200


def _point_scene(ds: xr.Dataset, point: xr.Dataset) -> Scene:
    base = Scene.from_attrs(ds.attrs)
    axes = ds.attrs["sweep_axes"].split()
    values = {name: point[name].item() for name in axes}
    return base.replace(**resolve_derived(base, values))


def simulated_multiring(ds: xr.Dataset) -> xr.DataArray:
    """Whether the line pinned again after its first depinning, at each point of a sweep.

    This is what Eq. 17 predicts, so it is read from the stick-phase count: next to the
    boundary the second stick phase lies just inside the first and carries almost no solute
    (1e-6 of it at theta_R/theta_e = 0.79, k_ev = 0.03), so the visible ``ring_count`` is
    1 there while the model did pin again.
    """
    return ds["stick_phase_count"] >= 2


def eq17_margin(ds: xr.Dataset) -> xr.DataArray:
    """log10(critical_k_ev / k_ev) at each point: positive where Eq. 17 allows multi-rings.

    -inf where Eq. 17 forbids a second ring at any k_ev (theta_R = 0 or theta_e). Its zero
    contour is the Eq. 17 boundary, placed between grid points by interpolation.
    """
    k_ev = ds["k_ev"] if "k_ev" in ds.coords else float(ds.attrs["scene_k_ev"])
    with np.errstate(divide="ignore"):
        margin = np.log10(ds["critical_k_ev"] / k_ev)
    margin.attrs = {"units": "1", "long_name": "log10(critical k_ev of Eq. 17 / k_ev)"}
    return margin


def boundary_disagreement(ds: xr.Dataset, explain: bool = True) -> xr.Dataset:
    """Points where the simulation and Eq. 17 disagree on multi-ring, beyond the grid spacing.

    A point disagrees within the grid spacing when Eq. 17's boundary passes between it
    and one of its grid neighbours (along any axis); such points are left out, the rest
    returned. Failed runs are left out too.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `reduced.sweep`.
    explain : bool
        Simulate each returned point once more to get its first depinning radius R_d and
        say whether R_d < g(theta_R), the creep explanation of the module docstring, holds.

    Returns
    -------
    xarray.Dataset
        Over dim ``point``: the axes' values, ``ring_count``, ``multiring_theory``,
        ``eq17_margin``, and with `explain` ``first_depinning_radius``,
        ``g_at_theta_r`` and ``explained_by_creep``.
    """
    dims = ds.attrs["sweep_axes"].split()
    theory_map = ds["multiring_theory"].transpose(*dims).values.astype(bool)
    sim_map = simulated_multiring(ds).transpose(*dims).values
    ok = succeeded(ds["outcome"].transpose(*dims).values)
    crossing = np.zeros_like(theory_map)
    for axis in range(theory_map.ndim):
        step = np.diff(theory_map, axis=axis) != 0
        before = [slice(None)] * theory_map.ndim
        after = [slice(None)] * theory_map.ndim
        before[axis], after[axis] = slice(None, -1), slice(1, None)
        crossing[tuple(before)] |= step
        crossing[tuple(after)] |= step
    far = (sim_map != theory_map) & ~crossing & ok
    index = np.argwhere(far)
    stacked = {name: ("point", ds[name].values[index[:, k]]) for k, name in enumerate(dims)}
    margin = eq17_margin(ds).transpose(*dims).values
    out = xr.Dataset(
        {
            **stacked,
            "ring_count": ("point", ds["ring_count"].transpose(*dims).values[far]),
            "stick_phase_count": ("point", ds["stick_phase_count"].transpose(*dims).values[far]),
            "multiring_theory": ("point", theory_map[far].astype(np.int8)),
            "eq17_margin": ("point", margin[far]),
        }
    )
    if explain:
        radius, g_r = np.empty(len(index)), np.empty(len(index))
        for n in range(len(index)):
            scene = _point_scene(ds, out.isel(point=n))
            run = simulate(scene, throw=False)
            stick = np.flatnonzero(np.diff((run["state"].values == STATE_STICK).astype(int)) == -1)
            radius[n] = run["contact_radius"].values[stick[0]] if stick.size else np.nan
            g_r[n] = float(theory.g(scene, scene.theta_r))
        out["first_depinning_radius"] = ("point", radius, {"units": "R0"})
        out["g_at_theta_r"] = ("point", g_r, {"units": "R0", "long_name": "g(theta_R) of Eq. 19"})
        out["explained_by_creep"] = ("point", (radius >= g_r) == (out["stick_phase_count"].values >= 2))
    return out


def simulated_critical_k_ev(scene: Scene, rtol: float = 1e-6, span: float = 1e-4, numerics=None) -> float:
    """The largest k_ev at which the simulation forms a second ring, by bisection in log k_ev.

    The simulated counterpart of `theory.critical_k_ev` (Eq. 17) for the scene's other
    fields, searched in [span * Eq. 17 value, 10 * Eq. 17 value], assuming one crossing
    from multi-ring to single ring in that interval. NaN if no point of the interval forms
    two rings (Eq. 17's value is 0, or creep removes the second ring there). `rtol`, the
    width of the final bracket in log k_ev, must lie in (0, 1); below the spacing of
    floating-point numbers the bisection stops at that spacing (at most `MAX_BISECTIONS`
    halvings).
    """
    rtol = theory.check_tolerance(rtol, "rtol")
    span = theory.check_tolerance(span, "span")
    predicted = theory.critical_k_ev(scene)
    if predicted <= 0.0:
        return float("nan")

    def multiring(log_k):
        return run_summary(scene.replace(k_ev=float(np.exp(log_k))), numerics)["stick_phase_count"] >= 2

    low, high = np.log(predicted * span), np.log(predicted * 10.0)
    if not multiring(low):
        return float("nan")
    if multiring(high):
        return float(np.exp(high))
    for _ in range(MAX_BISECTIONS):
        mid = 0.5 * (low + high)
        if high - low <= rtol or not low < mid < high:
            break
        low, high = (mid, high) if multiring(mid) else (low, mid)
    return float(np.exp(low))
