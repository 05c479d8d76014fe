"""Figures of the reduced model: one run, and the phase diagram of a sweep.

The only module of `reduced` that draws: matplotlib is imported by the functions here
(on the file-only Agg backend unless one is already chosen), so ``import reduced`` never
loads it.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import xarray as xr

from . import theory
from .contract import Outcome, Scene, succeeded
from .contract.labels import figure_units, r_s_label, scene_title, si_scene_title
from .deposit import deposit_profile
from .image_read import load_image
from .phase import boundary_disagreement
from .simulate import simulate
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


def plot_run(ds: xr.Dataset, rings: xr.Dataset, profile: xr.DataArray, path=None, units: str = "paper"):
    """Four panels of a run: R(t), theta(t), mu(r) and the top view; saved if `path` given.

    `units` "paper" draws R/R0, t/tau_ev and radians; "si" (for a drop's run, which records its
    scales ``scale_*``) lengths in mm or um, times in s or min and angles in degrees.
    """
    from matplotlib.colors import LogNorm

    si, k, labels = figure_units(ds.attrs, units)
    plt = pyplot()
    # fixed margins: constrained layout would cost more than the whole run
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    fig.subplots_adjust(left=0.08, right=0.95, bottom=0.07, top=0.92, wspace=0.3, hspace=0.3)
    time = ds["time"].values * k["t"]
    ax = axes[0, 0]
    ax.plot(time, ds["contact_radius"].values * k["R"], color="C0")
    ax.plot(
        rings["time_pin"].values * k["t"], rings["radius_pin"].values * k["R"], "o", ms=3, color="C3", label="pinning"
    )
    # titles at a fixed height, where matplotlib would put them: placing them automatically
    # lays out every axis's tick labels once more (~0.1 s) to lift a title above tick labels
    # on top, which these axes do not have
    ax.set_title("Contact line", y=1.0)
    ax.set(xlabel=labels["t"], ylabel=labels["R"])
    ax.legend(loc="lower left")
    ax = axes[0, 1]
    ax.plot(time, ds["contact_angle"].values * k["theta"], color="C1")
    ax.axhline(ds.attrs["scene_theta_r"] * k["theta"], color="0.5", ls="--", lw=1, label=r"$\theta_R$")
    ax.axhline(ds.attrs["scene_theta_e"] * k["theta"], color="0.5", ls=":", lw=1, label=r"$\theta_e$")
    ax.set_title("Contact angle", y=1.0)
    ax.set(xlabel=labels["t"], ylabel=labels["theta"])
    ax.legend(loc="lower left")
    ax = axes[1, 0]
    r = profile["radius"].values * k["R"]
    ax.step(r, profile.values / k["R"] ** 2, where="mid", color="k", lw=0.8)
    ax.set_yscale("log")
    r_s = float(rings["innermost_ring_radius"]) if rings.sizes["ring"] else np.nan
    if np.isfinite(r_s):
        ax.axvline(r_s * k["R"], color="C3", ls="--", lw=1, label=r_s_label(rings, ds.attrs, si))
        ax.legend()
    ax.set_title("Deposit profile (annulus means)", y=1.0)
    ax.set(xlabel=labels["r"], ylabel=labels["mu"])
    ax = axes[1, 1]
    image = top_view(profile) / k["R"] ** 2  # per area in the axes' unit, as the profile panel
    positive = image[np.isfinite(image) & (image > 0)]
    norm = LogNorm(vmin=max(positive.min(), positive.max() * 1e-4), vmax=positive.max()) if positive.size else None
    extent = [-profile["r_edge_high"].values[-1] * k["R"], profile["r_edge_high"].values[-1] * k["R"]] * 2
    shown = ax.imshow(np.where(image > 0, image, np.nan), cmap="copper", norm=norm, extent=extent, origin="lower")
    ax.set_title("Dried spot, top view", y=1.0)
    ax.set(xlabel=labels["x"], ylabel=labels["y"], facecolor="0.93")
    per_area = f"solute fraction / {k['length']}$^2$" if si else "solute mass / $R_0^2$"
    fig.colorbar(shown, ax=ax, label=f"$\\mu$ ({per_area}, log scale)")
    title = si_scene_title(ds.attrs) if si else scene_title(ds.attrs)
    fig.suptitle(f"multiring reduced model: {title}, {ds.attrs['scene_friction']} friction", fontsize=10)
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
        The axes to draw; default ``k_ev`` upwards (as in the paper's Fig. 5) if it is an
        axis, else the sweep's first axis, and another axis across.
    ax : matplotlib Axes, optional
    **at
        Values of the other axes (nearest grid value); default their first value.

    Returns
    -------
    matplotlib Axes
        Failed points are crossed; points where the simulation leaves Eq. 17 by more than
        the grid spacing (see `boundary_disagreement`) are dotted.
    """
    plt = pyplot()
    x, y = _phase_axes(ds.attrs["sweep_axes"].split(), x, y, at)
    cut, others = _phase_cut(ds, x, y, at)
    px, py = _positions(cut[x]), _positions(cut[y])
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    _draw_ring_counts(plt, ax, cut, px, py)
    fine_x, fine_y, margin = _fine_eq17_margin(ds, x, y, {d: cut[d].item() for d in others})
    if (margin > 0).any() and (margin < 0).any():
        ax.contour(fine_x, fine_y, margin, levels=[0.0], colors="red", linewidths=1.5)
    ax.plot([], [], color="red", label="Eq. 17 boundary")
    _mark_points(ax, cut, x, y, px, py)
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


def _phase_axes(dims: list[str], x, y, at: dict) -> tuple[str, str]:
    """The drawn axes (see `plot_phase_diagram`), checked against the sweep's axes with `at`."""
    if len(dims) == 1:
        raise ValueError(f"the sweep has one axis ({dims[0]}); a phase diagram needs two")
    if y is None:  # k_ev upwards, as in the paper's Fig. 5, unless the caller says otherwise
        y = "k_ev" if "k_ev" in dims and x != "k_ev" else next(d for d in dims if d != x)
    x = next(d for d in dims if d != y) if x is None else x
    for name, value in (("x", x), ("y", y)):
        if value not in dims:
            raise ValueError(f"{name}={value!r} is not an axis of the sweep; axes are {dims}")
    if x == y:
        raise ValueError(f"x and y are both {x!r}; give two different axes")
    unknown = set(at) - set(dims)
    if unknown:
        raise ValueError(f"at={sorted(unknown)} are not axes of the sweep; axes are {dims}")
    return x, y


def _phase_cut(ds: xr.Dataset, x: str, y: str, at: dict) -> tuple[xr.Dataset, dict]:
    """The (y, x) plane at the other axes' values in `at` (nearest; default the first), and those values."""
    dims = ds.attrs["sweep_axes"].split()
    others = {d: at.get(d, ds[d].values[0]) for d in dims if d not in (x, y)}
    exact = {d: v for d, v in others.items() if v in ds[d].values}
    cut = ds.sel(exact)
    if len(exact) < len(others):
        cut = cut.sel({d: v for d, v in others.items() if d not in exact}, method="nearest")
    return cut.transpose(y, x, ...), others


def _draw_ring_counts(plt, ax, cut: xr.Dataset, px: np.ndarray, py: np.ndarray) -> None:
    """The visible-ring count in octaves (0, 1, 2, 3-4, 5-8, ...), with its colour bar."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    # octaves: a map spans one to hundreds of rings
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


def _mark_points(ax, cut: xr.Dataset, x: str, y: str, px: np.ndarray, py: np.ndarray) -> None:
    """Cross the failed points; circle those off Eq. 17 by more than the grid spacing."""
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
            label="off Eq. 17 beyond the grid spacing (the stuck line crept, see reduced.phase)",
        )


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


#: axis labels of the sweep axes, with the paper's symbols
_SYMBOLS = {
    "theta_0": r"initial angle $\theta_0$ (rad)",
    "theta_e": r"equilibrium angle $\theta_e$ (rad)",
    "theta_r": r"receding angle $\theta_R$ (rad)",
    "k_ev": r"evaporation number $k_\mathrm{ev}$",
    "C": r"friction logarithm $C$",
    "alpha": r"stick friction $\alpha$",
    "friction": "friction rule",
    "theta_r_ratio": r"$\theta_R/\theta_e$",
    "theta_0_ratio": r"$\theta_0/\theta_e$",
}


def _label(coord: xr.DataArray) -> str:
    if coord.name in _SYMBOLS:
        return _SYMBOLS[coord.name]
    units = coord.attrs.get("units")
    return f"{coord.attrs.get('long_name', coord.name)}" + (f" ({units})" if units and units != "1" else "")


def plot_fit(fit: xr.Dataset, path=None, image_rings: xr.Dataset | None = None):
    """The fit of `reduced.fit_rings`: measured rings against the fitted deposit, and chi2.

    Panels: the fitted model's deposit profile with the measured rings (+- sigma) and the
    model's rings; the residual of each ring in units of sigma; the chi2 surface over
    theta_R and C k_ev (if the fit stored one) with the profile-likelihood intervals; and
    the image's radial profile with the detected rings when `image_rings` (a
    `rings_from_image` result) is given, else measured against model radius per ring.
    Saved to `path` if given.
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    fig.subplots_adjust(left=0.08, right=0.96, bottom=0.07, top=0.9, wspace=0.28, hspace=0.32)
    scene = Scene.from_attrs(fit.attrs)
    _fit_deposit_panel(axes[0, 0], fit, scene)
    _fit_residual_panel(axes[0, 1], fit)
    tr, ck = _fit_surface_panel(fig, axes[1, 0], fit)
    if image_rings is not None and "profile" in image_rings:
        _image_profile_panel(axes[1, 1], image_rings)
    else:
        _fit_radii_panel(axes[1, 1], fit)
    fig.suptitle(
        rf"fit_rings: $\theta_R$ = {tr:.4g} rad, $C\,k_\mathrm{{ev}}$ = {ck:.3g} ($\theta_e$ = {scene.theta_e:g}, "
        rf"$\alpha$ = {fit.attrs['alpha_setting']}; {fit.attrs['interval_method']}, "
        rf"{100 * fit.attrs['confidence_level']:g} %)",
        fontsize=10,
    )
    if path is not None:
        fig.savefig(path, dpi=100, pil_kwargs={"compress_level": 1})
        plt.close(fig)
    return fig


def _fit_deposit_panel(ax, fit: xr.Dataset, scene: Scene) -> None:
    """The fitted model's deposit profile, the measured rings (+- sigma) and the model's pinning radii."""
    measured = fit["measured_radius"].values
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)  # a fitted alpha that creeps is the fit's finding
        run = simulate(scene, throw=False)
    profile = deposit_profile(run, np.linspace(0.0, 1.0, 1001))
    positive = np.where(profile.values > 0, profile.values, np.nan)
    ax.step(profile["radius"].values, positive, where="mid", color="0.3", lw=0.8, label="fitted model's deposit")
    ax.set_yscale("log")
    top = np.nanmax(positive) if np.isfinite(positive).any() else 1.0
    ax.errorbar(
        measured,
        np.full(measured.size, top * 2.0),
        xerr=fit["sigma"].values,
        fmt="v",
        color="C3",
        ms=6,
        capsize=3,
        label=r"measured rings ($\pm\sigma$)",
    )
    for k, r in enumerate(fit["model_radius_pin"].values):
        ax.axvline(r, color="C0", lw=0.6, ls=":", label="model rings (pinning radius)" if k == 0 else None)
    ax.set(xlabel=r"radius $r/R_0$", ylabel=r"deposit density $\mu$ (per $R_0^2$)", xlim=(0, 1.02))
    ax.set_title("Measured rings against the fitted model's deposit", fontsize="medium")
    ax.legend(loc="lower left", fontsize="small")


def _fit_residual_panel(ax, fit: xr.Dataset) -> None:
    """Each ring's residual in units of sigma, with chi2 in the title."""
    index = np.arange(fit.sizes["ring"])
    ax.axhspan(-1, 1, color="C2", alpha=0.15, label=r"$\pm 1\sigma$")
    ax.axhline(0, color="0.4", lw=0.8)
    normalized = fit["normalized_residual"].values
    ax.plot(index + 1, normalized, "o-", color="C3")
    reach = max(2.0, 1.15 * float(np.max(np.abs(normalized))))
    ax.set_ylim(-reach, reach)
    ax.set(xlabel="ring (1 = outermost)", ylabel=r"(measured - model) / $\sigma$", xticks=index + 1)
    ax.set_title(
        rf"Residuals: $\chi^2$ = {fit.attrs['chi2_min']:.3g} for {fit.attrs['degrees_of_freedom']} degrees of freedom",
        fontsize="medium",
    )
    ax.legend(loc="upper right", fontsize="small")


def _fit_surface_panel(fig, ax, fit: xr.Dataset) -> tuple[float, float]:
    """The chi2 surface (if stored) and the best fit with its intervals; returns (theta_R, C k_ev)."""
    estimate, lo, hi = fit["estimate"], fit["lower"], fit["upper"]
    tr = estimate.sel(parameter="theta_r").item()
    ck = estimate.sel(parameter="c_k_ev").item()
    if "chi2_surface" in fit:
        _draw_chi2_surface(fig, ax, fit)
    ax.errorbar(
        tr,
        ck,
        xerr=[[tr - lo.sel(parameter="theta_r").item()], [hi.sel(parameter="theta_r").item() - tr]],
        yerr=[[ck - lo.sel(parameter="c_k_ev").item()], [hi.sel(parameter="c_k_ev").item() - ck]],
        fmt="*",
        color="C3",
        ms=12,
        capsize=4,
        label="best fit, profile-likelihood intervals",
    )
    span = fit["surface_c_k_ev"].values if "chi2_surface" in fit else np.array([lo.sel(parameter="c_k_ev"), ck])
    wide = np.nanmax(span) > 10.0 * np.nanmin(span)  # a log axis only where C k_ev spans a decade
    ax.set(yscale="log" if wide else "linear", xlabel=r"receding angle $\theta_R$ (rad)", ylabel=r"$C\,k_\mathrm{ev}$")
    ax.set_title("Likelihood surface" if "chi2_surface" in fit else "Best fit (no surface stored)", fontsize="medium")
    ax.legend(loc="lower right", fontsize="small", facecolor="0.9")
    return tr, ck


def _draw_chi2_surface(fig, ax, fit: xr.Dataset) -> None:
    """chi2 - chi2_min over (theta_R, C k_ev), the cells inside the interval, and the valley's floor."""
    from matplotlib.colors import LogNorm

    rise = fit["chi2_surface"].values.T - fit.attrs["chi2_min"]
    x, y = fit["surface_theta_r"].values, fit["surface_c_k_ev"].values
    shown = ax.pcolormesh(x, y, np.clip(rise, 1e-2, 1e4), norm=LogNorm(1e-2, 1e4), cmap="viridis_r", shading="nearest")
    fig.colorbar(shown, ax=ax, label=r"$\chi^2 - \chi^2_{min}$")
    # the valley is often narrower than a grid cell, where a contour line shrinks to dots:
    # the cells inside the confidence region are outlined instead
    inside_y, inside_x = np.nonzero(rise <= fit.attrs["delta_chi2"])
    ax.plot(
        x[inside_x],
        y[inside_y],
        "s",
        ms=5,
        mfc="none",
        mec="C3",
        mew=1.0,
        label=rf"grid cells with $\Delta\chi^2 \leq$ {fit.attrs['delta_chi2']:.3g} "
        rf"({100 * fit.attrs['confidence_level']:g} %)",
    )
    ax.plot(x, fit["profile_c_k_ev"].values, color="k", lw=0.8, ls="--", label=r"valley floor (profile of $\theta_R$)")


def _image_profile_panel(ax, image_rings: xr.Dataset) -> None:
    """The image's radial profile with the rings `rings_from_image` detected."""
    rr = image_rings["profile_radius"]
    ax.plot(rr.values, image_rings["profile"].values, color="0.3", lw=0.8, label="azimuthal mean")
    for k, r in enumerate(image_rings["radius"].values):
        ax.axvline(r, color="C3", lw=0.8, ls="--", label="detected rings" if k == 0 else None)
    ax.set(xlabel=f"radius ({rr.attrs.get('units', 'px')})", ylabel="deposit signal (background subtracted)")
    where = "given" if image_rings.attrs["center_source"] == "given" else "found"
    ax.set_title(f"Image: {image_rings.attrs['polarity']} rings, centre {where}", fontsize="medium")
    ax.legend(loc="upper right", fontsize="small")


def _fit_radii_panel(ax, fit: xr.Dataset) -> None:
    """Measured against model radius, ring by ring."""
    index = np.arange(fit.sizes["ring"])
    measured = fit["measured_radius"].values
    ax.errorbar(index + 1, measured, yerr=fit["sigma"].values, fmt="o", color="C3", capsize=3, label="measured")
    model_label = f"model ({fit.attrs['ring_position']})"
    ax.plot(index + 1, fit["model_radius"].values, "s", mfc="none", color="C0", label=model_label)
    ax.set(xlabel="ring (1 = outermost)", ylabel=r"radius $r/R_0$", xticks=index + 1)
    ax.set_title("Ring radii", fontsize="medium")
    ax.legend(loc="upper right", fontsize="small")


# ----------------------------------------------------------------------------- a photograph
#: the longest side of the image as drawn (pixels of the figure's raster; larger images are binned)
DRAWN_SIDE = 1200


def plot_image_rings(image, rings: xr.Dataset, path=None):
    """The image in grey with each detected ring's ellipse, the centre and the radii in the legend.

    `image` is what was given to `rings_from_image` (an array or a file), `rings` its result.
    The left panel is the whole image; the right zooms on the outermost ring's edge, where a
    misplaced centre or a wrong axis ratio shows as a ring drawn off the deposit's ring.
    Saved to `path` if given.
    """
    from matplotlib.patches import Ellipse  # imported here: matplotlib only when a figure is drawn

    data, source = load_image(image)
    step = max(1, int(np.ceil(max(data.shape) / DRAWN_SIDE)))
    shown = data[::step, ::step]
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 6.2), constrained_layout=True)
    attrs = rings.attrs
    cx, cy = attrs["center_x"], attrs["center_y"]
    q, angle = attrs["axis_ratio"], attrs["major_axis_angle"]
    radii = rings["radius_pixels"].values
    with np.errstate(divide="ignore", invalid="ignore"):
        uncertainty = rings["radius_uncertainty"].values / rings["radius"].values * radii
    low, high = np.percentile(shown, [0.5, 99.5])
    for k, ax in enumerate(axes):
        ax.imshow(
            shown,
            cmap="gray",
            vmin=low,
            vmax=high if high > low else low + 1.0,
            extent=(-0.5, data.shape[1] - 0.5, data.shape[0] - 0.5, -0.5),
            interpolation="nearest" if k else "antialiased",
        )
        for j, r in enumerate(radii):
            ax.add_patch(
                Ellipse(
                    (cx, cy),
                    2.0 * r,
                    2.0 * q * r,
                    angle=angle,
                    fill=False,
                    color=f"C{j % 10}",
                    lw=1.0 if k == 0 else 1.5,
                    ls="--" if k else "-",
                    label=f"ring {j + 1}: {r:.1f} +- {uncertainty[j]:.2f} px" if k == 0 else None,
                )
            )
        if np.isfinite(cx):
            ax.plot(cx, cy, "+", color="C3", ms=14, mew=2, label="centre" if k == 0 else None)
        ax.set(xlabel="x (pixels)", ylabel="y (pixels)")
    if radii.size:
        # the zoom: the outermost ring where it is furthest along the major axis, inside the frame
        r0 = radii[0]
        half = max(25.0, 0.12 * r0)
        direction = np.radians(angle)
        for sign in (1.0, -1.0):
            x, y = cx + sign * r0 * np.cos(direction), cy + sign * r0 * np.sin(direction)
            if 0 <= x < data.shape[1] and 0 <= y < data.shape[0]:
                break
        axes[1].set(xlim=(x - half, x + half), ylim=(y + half, y - half))
        axes[1].set_title("the outermost ring's edge, zoomed (dashed: the ring as detected)", fontsize="medium")
    axes[0].legend(loc="upper right", fontsize="x-small", framealpha=0.8)
    axes[0].set_title(
        f"{len(radii)} rings; centre ({cx:.1f}, {cy:.1f}) px, axis ratio {q:.4f} at {angle:.0f} deg"
        f" ({attrs['polarity']}, noise {attrs['noise']:.3g})",
        fontsize="medium",
    )
    fig.suptitle(f"rings_from_image: {source}", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=100)
        plt.close(fig)
    return fig
