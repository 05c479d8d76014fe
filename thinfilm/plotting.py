"""The figure of a thin-film run: profiles, R(t), theta(t) and the deposit."""

from __future__ import annotations

import numpy as np


def plot_run(ds, path=None, n_profiles: int = 8):
    """Profiles h(r) at a few times, R(t), the three contact angles and the deposit.

    Returns the matplotlib Figure; writes it to `path` if given.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    time = ds["time"].values
    ax = axes[0, 0]
    for k in np.unique(np.linspace(0, time.size - 1, n_profiles).astype(int)):
        ax.plot(ds["r"].values[k], ds["film_height"].values[k], label=f"t={time[k]:.3f}")
    ax.set(xlabel="r / R0", ylabel="h / R0", title="film height")
    ax.legend(fontsize="small")
    ax = axes[0, 1]
    ax.plot(time, ds["contact_radius"].values)
    ax.set(xlabel="t / tau_ev", ylabel="R / R0", title="contact radius")
    ax = axes[1, 0]
    for name, label in (
        ("contact_angle_volume", "apparent (volume)"),
        ("contact_angle_fit", "fitted parabola"),
        ("contact_angle_local", "local slope"),
    ):
        ax.plot(time, ds[name].values, label=label)
    ax.axhline(ds.attrs["scene_theta_r"], color="k", lw=0.5, ls="--")
    ax.set(xlabel="t / tau_ev", ylabel="theta (rad)", title="contact angle")
    ax.legend(fontsize="small")
    ax = axes[1, 1]
    ax.plot(ds["r_deposit"].values, ds["deposit"].values)
    ax.set(xlabel="r / R0", ylabel="deposit (initial mass / R0^2)", title="deposit", yscale="log")
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def to_storage(ds):
    """The film heights of a dataset as a py-pde MemoryStorage on a PolarSymGrid of xi.

    For py-pde's own plotting and movies, e.g. ``pde.plot_kymograph(to_storage(ds))``.
    """
    import pde

    grid = pde.PolarSymGrid(1.0, ds.sizes["cell"])
    storage = pde.MemoryStorage()
    field = pde.ScalarField(grid, ds["film_height"].values[0], label="h")
    storage.start_writing(field)
    for k, t in enumerate(ds["time"].values):
        storage.append(pde.ScalarField(grid, ds["film_height"].values[k], label="h"), float(t))
    storage.end_writing()
    return storage
