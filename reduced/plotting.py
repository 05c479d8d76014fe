"""Figures of one run: R(t), theta(t), the deposit profile and a top view of the dried spot."""

from __future__ import annotations

import numpy as np
import xarray as xr


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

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
    ax.set(xlabel=r"radius $r/R_0$", ylabel=r"deposit density $\mu$ (solute mass / $R_0^2$)",
           title="Deposit profile (annulus means)")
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
