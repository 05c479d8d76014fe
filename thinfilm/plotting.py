"""The figure of a thin-film run: profiles, R(t), theta(t) and the deposit.

The only module of the thin film that uses matplotlib, and only inside `plot_run`, so that
``import thinfilm`` does not load it.
"""

from __future__ import annotations

import textwrap

import numpy as np

from .model import ThinFilmModel


def plot_run(ds, path=None, n_profiles: int = 8):
    """Profiles h(r) at a few times, R(t), the three contact angles and the deposit of a run.

    The title names the scene, the model choices and the grid (`figure_title`). Returns
    the matplotlib Figure; writes it to `path` if given.
    """
    # imported here: matplotlib costs ~0.5 s, and only a figure needs it
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    fig.suptitle(figure_title(ds), fontsize=10)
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


def figure_title(ds) -> str:
    """The figure's title: the scene (as the reduced model's figure names it), the model
    choices, the grid and the outcome, from the dataset's attributes."""
    names = ("theta_0", "theta_e", "theta_r", "k_ev", "C", "alpha")
    scene = ", ".join(f"{k}={ds.attrs['scene_' + k]:g}" for k in names)
    model = ThinFilmModel.from_attrs(ds.attrs)
    outcome = textwrap.fill(ds.attrs["outcome_message"], width=130)
    return (
        f"multiring thin film: {scene}, {ds.attrs['scene_friction']}\n"
        f"angle={model.angle}, evaporation={model.evaporation}, cut-off={model.cutoff_height:g},"
        f" n_cells={ds.sizes['cell']}\n{outcome}"
    )
