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
explanation with a full run of each; the phase diagram circles them.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import theory
from .scene import Scene
from .simulate import simulate

#: outcome codes from which on a run failed (see `reduced.sweep.OUTCOME_NAMES`)
_FAILED = 2


def _point_scene(ds: xr.Dataset, point: xr.Dataset) -> Scene:
    from .sweep import resolve_derived

    base = Scene.from_attrs(ds.attrs)
    axes = ds.attrs["sweep_axes"].split()
    values = {name: point[name].item() for name in axes}
    return base.replace(**resolve_derived(base, values))


def simulated_multiring(ds: xr.Dataset) -> xr.DataArray:
    """Whether each point of a sweep dried with two rings or more."""
    return ds["ring_count"] >= 2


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
    ok = ds["outcome"].transpose(*dims).values < _FAILED
    ok &= ds["outcome"].transpose(*dims).values >= 0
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
            "multiring_theory": ("point", theory_map[far].astype(np.int8)),
            "eq17_margin": ("point", margin[far]),
        }
    )
    if explain:
        radius, g_r = np.empty(len(index)), np.empty(len(index))
        for n in range(len(index)):
            scene = _point_scene(ds, out.isel(point=n))
            run = simulate(scene, throw=False)
            stick = np.flatnonzero(np.diff((run["state"].values == 1).astype(int)) == -1)
            radius[n] = run["contact_radius"].values[stick[0]] if stick.size else np.nan
            g_r[n] = float(theory.g(scene, scene.theta_r))
        out["first_depinning_radius"] = ("point", radius, {"units": "R0"})
        out["g_at_theta_r"] = ("point", g_r, {"units": "R0", "long_name": "g(theta_R) of Eq. 19"})
        out["explained_by_creep"] = ("point", (radius >= g_r) == (out["ring_count"].values >= 2))
    return out


def simulated_critical_k_ev(scene: Scene, rtol: float = 1e-6, span: float = 1e-4, numerics=None) -> float:
    """The largest k_ev at which the simulation forms a second ring, by bisection in log k_ev.

    The simulated counterpart of `theory.critical_k_ev` (Eq. 17) for the scene's other
    fields, searched in [span * Eq. 17 value, 10 * Eq. 17 value], assuming one crossing
    from multi-ring to single ring in that interval. NaN if no point of the interval forms
    two rings (Eq. 17's value is 0, or creep removes the second ring there).
    """
    predicted = theory.critical_k_ev(scene)
    if predicted <= 0.0:
        return float("nan")
    from .simulate import run_summary

    def multiring(log_k):
        return run_summary(scene.replace(k_ev=float(np.exp(log_k))), numerics)["ring_count"] >= 2

    low, high = np.log(predicted * span), np.log(predicted * 10.0)
    if not multiring(low):
        return float("nan")
    if multiring(high):
        return float(np.exp(high))
    while high - low > rtol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if multiring(mid) else (low, mid)
    return float(np.exp(low))


def _log_spaced(values: np.ndarray) -> bool:
    if values.dtype.kind != "f" or values.size < 3 or (values <= 0).any():
        return False
    ratios = np.diff(np.log(values))
    return bool(np.allclose(ratios, ratios[0], rtol=1e-6) and values.max() / values.min() > 50)


_COUNT_EDGES = np.array([-0.5, 0.5, 1.5, 2.5, 4.5, 8.5, 16.5, 32.5, 64.5, 128.5, 256.5, np.inf])
_COUNT_LABELS = ["0", "1", "2", "3-4", "5-8", "9-16", "17-32", "33-64", "65-128", "129-256", ">256"]


def plot_phase_diagram(ds: xr.Dataset, x: str | None = None, y: str | None = None, ax=None, **at):
    """Draw ring count over two axes of a sweep, with the Eq. 17 boundary over it.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `reduced.sweep` (or a store read with ``xarray.open_dataset``).
    x, y : str, optional
        The axes to draw; default the sweep's first two (``y`` the first).
    ax : matplotlib Axes, optional
    **at
        Values of the other axes (nearest grid value); default their first value.

    Returns
    -------
    matplotlib Axes
        Failed points are crossed; points where the simulation leaves Eq. 17 by more than
        the grid spacing (see `boundary_disagreement`) are dotted.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    dims = ds.attrs["sweep_axes"].split()
    if len(dims) == 1:
        raise ValueError(f"the sweep has one axis ({dims[0]}); a phase diagram needs two")
    y = dims[0] if y is None else y
    x = next(d for d in dims if d != y) if x is None else x
    for name, value in (("x", x), ("y", y)):
        if value not in dims:
            raise ValueError(f"{name}={value!r} is not an axis of the sweep; axes are {dims}")
    if x == y:
        raise ValueError(f"x and y are both {x!r}; give two different axes")
    unknown = set(at) - set(dims)
    if unknown:
        raise ValueError(f"at={sorted(unknown)} are not axes of the sweep; axes are {dims}")
    others = {d: at.get(d, ds[d].values[0]) for d in dims if d not in (x, y)}
    exact = {d: v for d, v in others.items() if v in ds[d].values}
    cut = ds.sel(exact)
    if len(exact) < len(others):
        cut = cut.sel({d: v for d, v in others.items() if d not in exact}, method="nearest")
    cut = cut.transpose(y, x, ...)
    px, py = _positions(cut[x]), _positions(cut[y])

    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    # ring counts in octaves (0, 1, 2, 3-4, 5-8, ...): a map spans one to hundreds of rings
    colors = [(0.85, 0.85, 0.85), (0.55, 0.55, 0.55)]
    colors += list(plt.get_cmap("viridis")(np.linspace(0.0, 1.0, len(_COUNT_LABELS) - 2)))
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(len(_COUNT_LABELS) + 1) - 0.5, cmap.N)
    count = cut["ring_count"].values
    octave = np.digitize(count, _COUNT_EDGES[1:-1]).astype(float)
    octave[cut["outcome"].values < 0] = np.nan  # the run raised: no count
    mesh = ax.pcolormesh(px, py, octave, cmap=cmap, norm=norm, shading="nearest")
    bar = plt.colorbar(mesh, ax=ax, ticks=np.arange(len(_COUNT_LABELS)))
    bar.ax.set_yticklabels(_COUNT_LABELS)
    bar.set_label("rings (simulation)")

    fine_x, fine_y, margin = _fine_eq17_margin(ds, x, y, {d: cut[d].item() for d in others})
    if (margin > 0).any() and (margin < 0).any():
        ax.contour(fine_x, fine_y, margin, levels=[0.0], colors="red", linewidths=1.5)
    ax.plot([], [], color="red", label="Eq. 17 boundary")

    failed = (cut["outcome"] >= _FAILED) | (cut["outcome"] < 0)
    if failed.any():
        yy, xx = np.nonzero(failed.values)
        ax.plot(px[xx], py[yy], "kx", ms=3, label="run failed")
    off = boundary_disagreement(cut.assign_attrs(sweep_axes=f"{y} {x}"), explain=False)
    if off.sizes["point"]:
        ox = px[[list(cut[x].values).index(v) for v in off[x].values]]
        oy = py[[list(cut[y].values).index(v) for v in off[y].values]]
        ax.plot(
            ox, oy, "o", mfc="none", mec="magenta", ms=2.5, mew=0.6,
            label="off Eq. 17 beyond grid spacing",
        )
    for name, axis, scale in ((x, ax.xaxis, ax.set_xscale), (y, ax.yaxis, ax.set_yscale)):
        if _discrete(cut[name]):  # strings or inf: one evenly spaced column per value
            axis.set_ticks(np.arange(cut[name].size))
            axis.set_ticklabels([f"{v:g}" if isinstance(v, float) else str(v) for v in cut[name].values.tolist()])
        elif _log_spaced(cut[name].values):
            scale("log")
    ax.set_xlabel(_label(cut[x]))
    ax.set_ylabel(_label(cut[y]))
    title = ", ".join(f"{k}={cut[k].item():g}" if cut[k].dtype.kind == "f" else f"{k}={cut[k].item()}" for k in others)
    ax.set_title(f"ring count{'; ' + title if title else ''}", fontsize="medium")
    # below the axes: inside, any corner may hide the boundary or the circled points
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=3, fontsize="small", frameon=False)
    return ax


def _fine_eq17_margin(ds: xr.Dataset, x: str, y: str, others: dict, n: int = 401):
    """log10(critical_k_ev / k_ev) on an n x n grid spanning the drawn axes.

    The boundary is drawn from Eq. 17 itself, not interpolated between sweep points, so a
    coarse sweep shows where its points fall against the exact line.
    """
    from types import SimpleNamespace

    from .sweep import resolve_derived

    def fine(name):
        v = ds[name].values
        if _discrete(ds[name]):
            return np.arange(v.size), v
        v = (np.geomspace if _log_spaced(v) else np.linspace)(v.min(), v.max(), n)
        return v, v

    (fx, vx), (fy, vy) = fine(x), fine(y)
    base = Scene.from_attrs(ds.attrs)
    point = {**others, x: vx[None, :], y: vy[:, None]}
    used = ("theta_0", "theta_e", "theta_r", "k_ev", "C")
    fields = {f: getattr(base, f) for f in used}
    fields.update({k: v for k, v in resolve_derived(base, point).items() if k in used})
    # critical_k_ev is plain arithmetic on the fields, so it takes arrays in a namespace
    # standing in for a Scene (one formula, evaluated on the whole plane at once).
    scene = SimpleNamespace(**{k: np.asarray(v, dtype=float) for k, v in fields.items()})
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.log10(theory.critical_k_ev(scene) / scene.k_ev)
    margin = np.broadcast_to(np.where(np.isfinite(margin), margin, -10.0), (fy.size, fx.size))
    return fx, fy, margin


def _discrete(coord: xr.DataArray) -> bool:
    return coord.dtype.kind not in "fiu" or not np.isfinite(coord.values).all()


def _positions(coord: xr.DataArray) -> np.ndarray:
    """Where a coordinate's values are drawn: at their values, or at 0, 1, ... if discrete."""
    return np.arange(coord.size, dtype=float) if _discrete(coord) else coord.values.astype(float)


def _label(coord: xr.DataArray) -> str:
    units = coord.attrs.get("units")
    return f"{coord.attrs.get('long_name', coord.name)}" + (f" ({units})" if units and units != "1" else "")
