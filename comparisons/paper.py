"""The paper's Figs. 2-6, redrawn from simulations with the captions' parameters.

All figures use theta_0 = theta_e = 0.4 and alpha = 100 as the paper does, and C = 10,
the assumed default (the paper gives no value of C). Fig. 3's caption also says R0 = 4;
in the paper's dimensionless units R0 drops out, so the profiles are drawn against r/R0.
"""

from __future__ import annotations

import pathlib
import warnings

import numpy as np
import xarray as xr

import reduced
from reduced import Scene, deposit_profile, ring_table, simulate, theory
from reduced.contract import write_netcdf
from reduced.plotting import pyplot

from .progress import Stages

PAPER_SCENE = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=100.0)
FIG3_THETA_R = (0.0, 0.08, 0.16, 0.24, 0.32, 0.4)
FIG4A_THETA_R = (0.08, 0.16, 0.24, 0.32)
FIG4B_K_EV = (5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
FIG5_THETA_E = (0.2, 0.4, 0.6)


def fig2_motion(path):
    """Fig. 2: stick-slip R(t) and theta(t) (k_ev = 1e-3, theta_R = 0.2)."""
    plt = pyplot()
    ds = simulate(PAPER_SCENE)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    a.plot(ds.time, ds.contact_radius, color="C0")
    a.set(xlabel=r"$t/\tau_\mathrm{ev}$", ylabel=r"$R(t)/R_0$", title="(a) contact line")
    b.plot(ds.time, ds.contact_angle, color="C1")
    b.axhline(PAPER_SCENE.theta_r, ls="--", color="0.5", lw=1, label=r"$\theta_R$")
    b.axhline(PAPER_SCENE.theta_e, ls=":", color="0.5", lw=1, label=r"$\theta_e$")
    b.set(xlabel=r"$t/\tau_\mathrm{ev}$", ylabel=r"$\theta$ (rad)", title="(b) contact angle")
    b.legend()
    fig.suptitle(r"Fig. 2: $k_\mathrm{ev}=10^{-3}$, $\theta_R=0.2$, $\theta_0=\theta_e=0.4$, $\alpha=100$, $C=10$")
    return _save(fig, path, ds[["contact_radius", "contact_angle", "volume", "state"]])


def fig3_patterns(path):
    """Fig. 3: deposit profiles for theta_R from 0 (coffee ring) to 0.4 (mountain)."""
    plt = pyplot()
    edges = np.linspace(0.0, 1.0, 501)
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), constrained_layout=True, sharex=True)
    profiles = []
    for ax, theta_r, letter in zip(axes.flat, FIG3_THETA_R, "abcdef"):
        ds = simulate(PAPER_SCENE.replace(theta_r=theta_r))
        mu = deposit_profile(ds, edges)
        profiles.append(mu.values)
        ax.fill_between(mu.radius, mu.values, step="mid", color="0.35")
        ax.set_yscale("log")
        ax.set_ylim(1e-3, max(float(mu.max()) * 2, 1.0))
        rings = ring_table(ds)
        n = int(rings.ring_count)
        ax.set_title(rf"({letter}) $\theta_R={theta_r:.2f}$: {n} visible ring{'s' if n != 1 else ''}", fontsize=10)
        ax.set(xlabel=r"$r/R_0$" if letter in "def" else "", ylabel=r"deposit density $\mu$ (per $R_0^2$)")
        if n and float(rings.creep[0]) > 0.05:  # the coffee ring: a finite stick friction lets the line move
            ax.text(
                0.05,
                0.9,
                f"alpha = 100: the stuck line creeps\nfrom R0 to {float(rings.radius_depin[0]):.2f} R0, a wide ring",
                transform=ax.transAxes,
                fontsize=8,
                va="top",
            )
    fig.suptitle(
        r"Fig. 3: deposit profiles, $k_\mathrm{ev}=10^{-3}$, $\theta_0=\theta_e=0.4$ (annulus means, 500 bins)"
    )
    data = xr.Dataset(
        {"deposit_density": (("theta_r", "r"), np.array(profiles), {"units": "1/R0^2", "long_name": "annulus mean"})},
        coords={"theta_r": ("theta_r", list(FIG3_THETA_R), {"units": "rad"}), "radius": ("r", mu.radius.values)},
    )
    return _save(fig, path, data)


def _spacing_panel(ax, scenes, labels, title):
    """Delta L against r between visible rings, Eq. 15 once per theta_R, R_S as staggered marks."""
    drawn_eq15 = set()
    grid = np.linspace(0, 1, 50)
    curves = []
    for i, (scene, label) in enumerate(zip(scenes, labels)):
        rings = ring_table(simulate(scene))
        # visible rings only: accumulation micro-rings (spacing -> 0) merge into the solid circle
        radii = rings.radius_pin.values[rings.visible.values == 1]
        curves.append((label, radii, float(rings.innermost_ring_radius)))
        ax.plot(radii[:-1], radii[:-1] - radii[1:], "o-", ms=4, color=f"C{i}", label=label)
        if scene.theta_r not in drawn_eq15:  # scenes with one theta_R share one Eq. 15 line
            drawn_eq15.add(scene.theta_r)
            color = f"C{i}" if len({s.theta_r for s in scenes}) > 1 else "k"
            ax.plot(grid, theory.ring_spacing(scene, grid), ls=":", color=color, lw=1)
        r_s = float(rings.innermost_ring_radius)
        if np.isfinite(r_s):  # R_S as a triangle under the axis, one row per curve
            ax.plot(r_s, -0.1 - 0.035 * i, "^", color=f"C{i}", ms=6, transform=ax.get_xaxis_transform(), clip_on=False)
    ax.set(xlabel=r"$r/R_0$", ylabel=r"$\Delta L/R_0$", title=title, xlim=(0, 1.02), ylim=(0, None))
    ax.xaxis.labelpad = 12 + 6 * len(scenes)
    ax.legend(fontsize=8, title=r"dots: simulation; dotted: Eq. 15; $\blacktriangle$: $R_S$", title_fontsize=8)
    return curves


def fig4_spacing(path):
    """Fig. 4: inter-ring spacing against radius, for theta_R (a) and k_ev (b), with Eq. 15."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    panel_a = _spacing_panel(
        a,
        [PAPER_SCENE.replace(theta_r=t) for t in FIG4A_THETA_R],
        [rf"$\theta_R={t}$" for t in FIG4A_THETA_R],
        r"(a) $k_\mathrm{ev}=10^{-3}$",
    )
    panel_b = _spacing_panel(
        b,
        [PAPER_SCENE.replace(theta_r=0.3, k_ev=k) for k in FIG4B_K_EV],
        [rf"$k_{{ev}}={k:g}$" for k in FIG4B_K_EV],
        r"(b) $\theta_R=0.3$",
    )
    fig.suptitle(r"Fig. 4: $\Delta L$ against $r$ between visible rings; triangles: innermost ring $R_S$;"
                 r" $\theta_0=\theta_e=0.4$")  # fmt: skip
    curves = [(f"(a) {label}", radii, r_s) for label, radii, r_s in panel_a]
    curves += [(f"(b) {label}", radii, r_s) for label, radii, r_s in panel_b]
    width = max(radii.size for _, radii, _ in curves)
    padded = np.full((len(curves), width), np.nan)
    for k, (_, radii, _) in enumerate(curves):
        padded[k, : radii.size] = radii
    data = xr.Dataset(
        {
            "radius_pin": (("curve", "ring"), padded, {"units": "R0", "long_name": "visible rings, outermost first"}),
            "innermost_ring_radius": ("curve", [r_s for *_, r_s in curves], {"units": "R0"}),
        },
        coords={"curve": [label for label, *_ in curves]},
    )
    return _save(fig, path, data)


def phase_map(theta_e: float, ratios: np.ndarray, k_evs: np.ndarray, progress: bool = False) -> np.ndarray:
    """Visible-ring counts over (theta_R/theta_e, k_ev) for theta_0 = theta_e (rows: k_ev), by `sweep`."""
    base = PAPER_SCENE.replace(theta_0=theta_e, theta_e=theta_e, theta_r=0.0)
    with warnings.catch_warnings():  # the figure's title says where the line creeps
        warnings.simplefilter("ignore", theory.CreepWarning)
        result = reduced.sweep(base, k_ev=np.asarray(k_evs), theta_r_ratio=np.asarray(ratios), progress=progress)
    return result["ring_count"].transpose("k_ev", "theta_r_ratio").values


def fig5_phase_diagram(path, n_ratio=61, n_k=61, progress=True):
    """Fig. 5: multi-ring against single ring from simulations, with Eq. 17's boundary."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    plt = pyplot()
    ratios = np.linspace(0.0, 1.0, n_ratio)
    k_evs = np.geomspace(1e-5, 1e-1, n_k)
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.2), constrained_layout=True)
    cmap = ListedColormap(["#d9d9d9", "#4a90c2"])
    fine = np.linspace(1e-3, 1 - 1e-3, 400)
    maps = []
    for i, (ax, theta_e) in enumerate(zip(axes, FIG5_THETA_E)):
        counts = phase_map(theta_e, ratios, k_evs, progress=progress)
        maps.append(counts)
        ax.pcolormesh(ratios, k_evs, (counts >= 2).astype(int), cmap=cmap, vmin=0, vmax=1, shading="nearest")
        boundary = [theory.critical_k_ev(Scene(theta_0=theta_e, theta_e=theta_e, theta_r=x * theta_e)) for x in fine]
        ax.plot(fine, boundary, color="C3", lw=1.5, label="Eq. 17")
        ax.add_artist(
            ax.legend(
                handles=[
                    Patch(color="#4a90c2", label="2 or more visible rings"),
                    Patch(color="#d9d9d9", label="0 or 1"),
                ],
                loc="lower center",
                fontsize=7,
                framealpha=0.9,
            )
        )
        ax.set(
            yscale="log",
            xlabel=r"$\theta_R/\theta_e$",
            ylabel=r"$k_\mathrm{ev}$",
            ylim=(1e-5, 1e-1),
            title=rf"({'abc'[i]}) $\theta_e=\theta_0={theta_e}$: simulated",
        )
        ax.legend(loc="upper right", fontsize=8)
        axes[3].plot(fine, boundary, color=f"C{i}", label=rf"$\theta_e={theta_e}$")
    axes[3].set(
        yscale="log",
        xlabel=r"$\theta_R/\theta_e$",
        ylabel=r"$k_\mathrm{ev}$",
        ylim=(1e-5, 1e-1),
        title="(d) Eq. 17: multi-ring below",
    )
    axes[3].legend(fontsize=8)
    fig.suptitle(
        r"Fig. 5: simulated multi-ring region against Eq. 17; $\alpha=100$, $C=10$. Grey inside the blue at small"
        r" $\theta_R$ and $k_\mathrm{ev}$: the stuck line creeps ($\alpha$ below 1.5x Eq. 16) and its first ring smears"
    )
    data = xr.Dataset(
        {"ring_count": (("theta_e", "k_ev", "theta_r_ratio"), np.array(maps), {"long_name": "visible rings"})},
        coords={"theta_e": list(FIG5_THETA_E), "k_ev": k_evs, "theta_r_ratio": ratios},
    )
    return _save(fig, path, data)


def fig6_phase_space(path):
    """Fig. 6: (theta, R/R0) phase space, g(theta), trajectories and R_S (Eqs. 19-21)."""
    plt = pyplot()
    fig = plt.figure(figsize=(14, 7), constrained_layout=True)
    grid = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(grid[:, 0])
    theta = np.linspace(0.005, 0.3995, 800)
    for k_ev, color in ((1e-2, "C0"), (1e-3, "C1")):
        g = theory.g(PAPER_SCENE.replace(k_ev=k_ev), theta)
        ax.plot(theta, g, color=color, label=rf"$R=g(\theta)$, $k_{{ev}}={k_ev:g}$")
        ax.fill_between(theta, g, 1.0, where=g < 1.0, color=color, alpha=0.15)
    ax.axvline(PAPER_SCENE.theta_c, color="0.5", ls=":", lw=1, label=r"$\theta_c=\theta_e/\sqrt{2}$")
    ax.set(
        xlabel=r"$\theta$ (rad)",
        ylabel=r"$R/R_0$",
        ylim=(0, 1),
        xlim=(0, 0.4),
        title=r"(a) shaded: $\dot\theta>0$ in slip (the line pins again)",
    )
    ax.legend(fontsize=8)
    edges = np.linspace(0.0, 1.0, 401)
    runs = []
    for row, (k_ev, theta_r, eq) in enumerate(((0.01, 0.3, "Eq. 20"), (0.005, 0.2, "Eq. 21"))):
        scene = PAPER_SCENE.replace(k_ev=k_ev, theta_r=theta_r)
        ds = simulate(scene)
        runs.append(ds)
        traj = fig.add_subplot(grid[row, 1])
        traj.plot(ds.contact_angle, ds.contact_radius, "--", color="C3", lw=1, label="trajectory")
        traj.plot(theta, theory.g(scene, theta), color="k", lw=1, label=r"$R=g(\theta)$")
        traj.axvline(theta_r, color="0.4", lw=1, label=r"$\theta=\theta_R$")
        traj.set(
            xlabel=r"$\theta$ (rad)",
            ylabel=r"$R/R_0$",
            ylim=(0, 1.02),
            xlim=(0, 0.42),
            title=rf"({'bd'[row]}) $k_{{ev}}={k_ev}$, $\theta_R={theta_r}$",
        )
        traj.legend(fontsize=8)
        dep = fig.add_subplot(grid[row, 2])
        mu = deposit_profile(ds, edges)
        dep.fill_between(mu.radius, mu.values, step="mid", color="0.35")
        dep.set_yscale("log")
        r_s = theory.innermost_ring_radius(scene)
        r_sim = float(ring_table(ds).innermost_ring_radius)
        top = float(mu.max())
        dep.annotate(
            f"{eq}: $R_S$={r_s:.3f}",
            xy=(r_s, top * 0.3),
            xytext=(r_s, top * 3),
            arrowprops={"arrowstyle": "->", "color": "C3"},
            color="C3",
            ha="center",
            fontsize=8,
        )
        dep.axvline(r_sim, color="C2", ls=":", lw=1, label=f"simulated innermost ring {r_sim:.3f}")
        dep.set(xlabel=r"$r/R_0$", ylabel=r"$\mu$ (per $R_0^2$)", ylim=(1e-3, top * 10), title=f"({'ce'[row]}) deposit")
        dep.legend(fontsize=8, loc="lower left")
    fig.suptitle(r"Fig. 6: phase space of the model; $\theta_0=\theta_e=0.4$, $\alpha=100$, $C=10$")
    width = max(run.sizes["t"] for run in runs)
    trajectory = np.full((2, 2, width), np.nan)
    for k, run in enumerate(runs):
        trajectory[k, 0, : run.sizes["t"]] = run.contact_angle.values
        trajectory[k, 1, : run.sizes["t"]] = run.contact_radius.values
    g_curves = [theory.g(PAPER_SCENE.replace(k_ev=k), theta) for k in (1e-2, 1e-3)]
    cases = ["b: k_ev=0.01, theta_R=0.3", "d: k_ev=0.005, theta_R=0.2"]
    data = xr.Dataset(
        {
            "g": (("k_ev", "theta"), g_curves, {"units": "R0", "long_name": "R = g(theta), Eq. 19"}),
            "trajectory": (("case", "quantity", "sample"), trajectory),
        },
        coords={"k_ev": [1e-2, 1e-3], "theta": theta, "case": cases, "quantity": ["contact_angle", "contact_radius"]},
    )
    return _save(fig, path, data)


FIGURES = {
    "fig2_motion": fig2_motion,
    "fig3_patterns": fig3_patterns,
    "fig4_spacing": fig4_spacing,
    "fig5_phase_diagram": fig5_phase_diagram,
    "fig6_phase_space": fig6_phase_space,
}

#: the file formats a figure may be saved in
FORMATS = ("png", "pdf", "svg")


def _save(fig, path, data: xr.Dataset) -> xr.Dataset:
    """Save the figure (its format from `path`'s suffix), close it, and return the data drawn."""
    plt = pyplot()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return data.assign_attrs(
        figure=pathlib.Path(path).name,
        source="Wu, Man & Doi, Multi-ring deposition pattern of drying droplets",
        C_source="assumed default (the paper gives no value)",
    )


def draw_all(out: pathlib.Path, progress: bool = True, fmt: str = "png") -> list[pathlib.Path]:
    """Draw every figure into `out` in format `fmt`, each beside a netCDF file of its data.

    With `progress`, each figure is a stage (`comparisons.progress.Stages`): a bar on a
    terminal, one line per figure when piped. Returns the paths written (figure, data, ...).
    """
    if fmt not in FORMATS:
        raise ValueError(f"fmt={fmt!r} must be one of {FORMATS}")
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stages = Stages("paper", total=len(FIGURES), enabled=progress)
    paths = []
    try:
        for name, draw in FIGURES.items():
            stages.start(name)
            path = out / f"{name}.{fmt}"
            # Fig. 5's sweeps are one stage: no bar of their own under the stage's
            data = draw(path, progress=False) if draw is fig5_phase_diagram else draw(path)
            write_netcdf(data, out / f"{name}.nc")
            paths += [path, out / f"{name}.nc"]
    finally:
        stages.close()
    return paths
