"""Figures of the reduced model: one run, and the phase diagram of a sweep.

The only module of `reduced` that draws: matplotlib is imported by the functions here
(on the file-only Agg backend unless one is already chosen), so ``import reduced`` never
loads it.
"""

from __future__ import annotations

import sys

import numpy as np
import xarray as xr

from . import theory
from .contract import Outcome, Scene, succeeded
from .phase import boundary_disagreement
from .sweeps.grid import resolve_derived


def pyplot():
    """matplotlib.pyplot, on the file-only Agg backend unless a backend was chosen already."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:  # a notebook or GUI session keeps its backend
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def top_view(profile: xr.DataArray, pixels: int = 401) -> np.ndarray:
    """The deposit seen from above: an image of mu over the square [-1, 1]^2 (units of R0).

    Each pixel takes the annulus mean of the profile bin that contains its radius, so a
    ring of zero width (a pinned line) shows as a one-bin ring of finite density.
    """
    high = profile["r_edge_high"].values
    coords = np.linspace(-high[-1], high[-1], pixels)
    x, y = np.meshgrid(coords, coords)
    radius = np.hypot(x, y)
    index = np.searchsorted(high, radius, side="left")
    values = np.append(profile.values, np.nan)  # outside the last edge: blank
    return values[np.minimum(index, values.size - 1)]


def plot_run(ds: xr.Dataset, rings: xr.Dataset, profile: xr.DataArray, path=None):
    """Four panels of a run: R(t), theta(t), mu(r) and the top view; saved if `path` given."""
    from matplotlib.colors import LogNorm

    plt = pyplot()
    # fixed margins: constrained layout would cost more than the whole run
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    fig.subplots_adjust(left=0.08, right=0.95, bottom=0.07, top=0.92, wspace=0.3, hspace=0.3)
    time = ds["time"].values
    ax = axes[0, 0]
    ax.plot(time, ds["contact_radius"].values, color="C0")
    ax.plot(rings["time_pin"].values, rings["radius_pin"].values, "o", ms=3, color="C3", label="pinning")
    ax.set(xlabel=r"time $t/\tau_{ev}$", ylabel=r"contact radius $R/R_0$", title="Contact line")
    ax.legend(loc="lower left")
    ax = axes[0, 1]
    ax.plot(time, ds["contact_angle"].values, color="C1")
    ax.axhline(ds.attrs["scene_theta_r"], color="0.5", ls="--", lw=1, label=r"$\theta_R$")
    ax.axhline(ds.attrs["scene_theta_e"], color="0.5", ls=":", lw=1, label=r"$\theta_e$")
    ax.set(xlabel=r"time $t/\tau_{ev}$", ylabel=r"contact angle $\theta$ (rad)", title="Contact angle")
    ax.legend(loc="lower left")
    ax = axes[1, 0]
    r = profile["radius"].values
    ax.step(r, profile.values, where="mid", color="k", lw=0.8)
    ax.set_yscale("log")
    r_s = float(rings["innermost_ring_radius"]) if rings.sizes["ring"] else np.nan
    if np.isfinite(r_s):
        ax.axvline(r_s, color="C3", ls="--", lw=1, label=f"$R_S$ = {r_s:.4f}")
        ax.legend()
    ax.set(
        xlabel=r"radius $r/R_0$",
        ylabel=r"deposit density $\mu$ (solute mass / $R_0^2$)",
        title="Deposit profile (annulus means)",
    )
    ax = axes[1, 1]
    image = top_view(profile)
    positive = image[np.isfinite(image) & (image > 0)]
    norm = LogNorm(vmin=max(positive.min(), positive.max() * 1e-4), vmax=positive.max()) if positive.size else None
    extent = [-profile["r_edge_high"].values[-1], profile["r_edge_high"].values[-1]] * 2
    shown = ax.imshow(np.where(image > 0, image, np.nan), cmap="copper", norm=norm, extent=extent, origin="lower")
    ax.set(xlabel=r"$x/R_0$", ylabel=r"$y/R_0$", title="Dried spot, top view", facecolor="0.93")
    fig.colorbar(shown, ax=ax, label=r"$\mu$ (log scale)")
    scene = ", ".join(
        f"{k}={ds.attrs['scene_' + k]:g}" for k in ("theta_0", "theta_e", "theta_r", "k_ev", "C", "alpha")
    )
    fig.suptitle(f"multiring reduced model: {scene}", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=100, pil_kwargs={"compress_level": 1})
        plt.close(fig)
    return fig


def _log_spaced(values: np.ndarray) -> bool:
    if values.dtype.kind != "f" or values.size < 3 or (values <= 0).any():
        return False
    ratios = np.diff(np.log(values))
    return bool(np.allclose(ratios, ratios[0], rtol=1e-6) and values.max() / values.min() > 50)


_COUNT_EDGES = np.array([-0.5, 0.5, 1.5, 2.5, 4.5, 8.5, 16.5, 32.5, 64.5, 128.5, 256.5, np.inf])
_COUNT_LABELS = ["0", "1", "2", "3-4", "5-8", "9-16", "17-32", "33-64", "65-128", "129-256", ">256"]


def plot_phase_diagram(ds: xr.Dataset, x: str | None = None, y: str | None = None, ax=None, **at):
    """Draw the visible-ring count over two axes of a sweep, with the Eq. 17 boundary over it.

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
    from matplotlib.colors import BoundaryNorm, ListedColormap

    plt = pyplot()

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
    octave[cut["outcome"].values == Outcome.RAISED] = np.nan  # the run raised: no count
    mesh = ax.pcolormesh(px, py, octave, cmap=cmap, norm=norm, shading="nearest")
    bar = plt.colorbar(mesh, ax=ax, ticks=np.arange(len(_COUNT_LABELS)))
    bar.ax.set_yticklabels(_COUNT_LABELS)
    bar.set_label("visible rings (simulation)")

    fine_x, fine_y, margin = _fine_eq17_margin(ds, x, y, {d: cut[d].item() for d in others})
    if (margin > 0).any() and (margin < 0).any():
        ax.contour(fine_x, fine_y, margin, levels=[0.0], colors="red", linewidths=1.5)
    ax.plot([], [], color="red", label="Eq. 17 boundary")

    failed = ~succeeded(cut["outcome"])
    if failed.any():
        yy, xx = np.nonzero(failed.values)
        ax.plot(px[xx], py[yy], "kx", ms=3, label="run failed")
    off = boundary_disagreement(cut.assign_attrs(sweep_axes=f"{y} {x}"), explain=False)
    if off.sizes["point"]:
        ox = px[[list(cut[x].values).index(v) for v in off[x].values]]
        oy = py[[list(cut[y].values).index(v) for v in off[y].values]]
        ax.plot(
            ox,
            oy,
            "o",
            mfc="none",
            mec="magenta",
            ms=2.5,
            mew=0.6,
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
    ax.set_title(f"visible rings{'; ' + title if title else ''}", fontsize="medium")
    # below the axes: inside, any corner may hide the boundary or the circled points
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=3, fontsize="small", frameon=False)
    return ax


def _fine_eq17_margin(ds: xr.Dataset, x: str, y: str, others: dict, n: int = 401):
    """log10(critical_k_ev / k_ev) on an n x n grid spanning the drawn axes.

    The boundary is drawn from Eq. 17 itself, not interpolated between sweep points, so a
    coarse sweep shows where its points fall against the exact line.
    """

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
    a = {k: np.asarray(v, dtype=float) for k, v in fields.items()}  # arrays over the plane
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.log10(theory.critical_k_ev_of(a["theta_0"], a["theta_e"], a["theta_r"], a["C"]) / a["k_ev"])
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
