"""The figure of a thin-film run: profiles, R(t), theta(t) and the deposit.

The only module of the thin film that uses matplotlib, and only inside `plot_run`, so that
``import thinfilm`` does not load it.
"""

from __future__ import annotations

import textwrap

import numpy as np

from reduced.contract import at_time
from reduced.contract.labels import scene_title

from .model import ThinFilmModel


def plot_run(ds, path=None, n_profiles: int = 8, reduced=None, reduced_deposit=None):
    """Profiles h(r) at a few times, R(t), the three contact angles and the deposit of a run.

    The title names the scene, the model choices and the grid (`figure_title`). With
    `reduced` (a reduced-model Dataset of the same scene, in the shared result schema) the
    reduced model is drawn over the film, dashed: its parabola at the profiles' times, R(t),
    theta(t) and, with `reduced_deposit` (its deposit profile, a DataArray over ``r`` with a
    ``radius`` coordinate), its deposit. Returns the matplotlib Figure; writes it to `path`
    if given.
    """
    # imported here: matplotlib costs ~0.5 s, and only a figure needs it
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    fig.suptitle(figure_title(ds), fontsize=9)
    time = ds["time"].values
    overlay = dict(color="k", ls="--", lw=1.0)
    ax = axes[0, 0]
    for i, k in enumerate(np.unique(np.linspace(0, time.size - 1, n_profiles).astype(int))):
        ax.plot(ds["r"].values[k], ds["film_height"].values[k], color=f"C{i}", label=f"{time[k]:.3f}")
        if reduced is not None:
            sample = at_time(reduced, time[k])
            radius, height = float(sample["contact_radius"]), float(sample["height"])
            r = np.linspace(0.0, radius, 60)
            ax.plot(r, height * (1 - (r / radius) ** 2), color=f"C{i}", ls="--", lw=0.8)
    if reduced is not None:
        ax.plot([], [], **overlay, label="reduced (parabola)")
    ax.set(xlabel=r"radius $r/R_0$", ylabel=r"film height $h/R_0$", title="Film height")
    ax.legend(fontsize="small", title=r"time $t/\tau_\mathrm{ev}$", title_fontsize="small")
    ax = axes[0, 1]
    ax.plot(time, ds["contact_radius"].values, color="C0", label="thin film")
    if reduced is not None:
        ax.plot(reduced["time"].values, reduced["contact_radius"].values, **overlay, label="reduced model")
    ax.set(xlabel=r"time $t/\tau_\mathrm{ev}$", ylabel=r"contact radius $R/R_0$", title="Contact line")
    ax.legend(fontsize="small", loc="lower left")
    ax = axes[1, 0]
    for name, label in (
        ("contact_angle_volume", "thin film: apparent (volume)"),
        ("contact_angle_fit", "thin film: fitted parabola"),
        ("contact_angle_local", "thin film: local slope"),
    ):
        ax.plot(time, ds[name].values, label=label)
    if reduced is not None:
        ax.plot(reduced["time"].values, reduced["contact_angle"].values, **overlay, label="reduced model")
    ax.axhline(ds.attrs["scene_theta_r"], color="0.5", lw=0.8, ls=":", label=r"$\theta_R$")
    ax.set(xlabel=r"time $t/\tau_\mathrm{ev}$", ylabel=r"contact angle $\theta$ (rad)", title="Contact angle")
    ax.legend(fontsize="small", loc="lower left")
    ax = axes[1, 1]
    ax.plot(ds["r_deposit"].values, ds["deposit"].values, color="C0", label="thin film")
    if reduced_deposit is not None:
        ax.step(reduced_deposit["radius"].values, reduced_deposit.values, where="mid", **overlay, label="reduced model")
    ax.set(
        xlabel=r"radius $r/R_0$",
        ylabel=r"deposit density $\mu$ (solute mass / $R_0^2$)",
        title="Deposit (annulus means)",
        yscale="log",
    )
    positive = ds["deposit"].values[ds["deposit"].values > 0]
    if positive.size:  # the reduced model's empty centre would stretch the axis to 1e-300
        ax.set_ylim(bottom=positive.min() / 10)
    ax.legend(fontsize="small", loc="lower center")
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def figure_title(ds) -> str:
    """The figure's title: the scene (with the symbols of the reduced model's figures), the
    model choices, the grid and the outcome, from the dataset's attributes."""
    scene = scene_title(ds.attrs)
    model = ThinFilmModel.from_attrs(ds.attrs)
    outcome = textwrap.fill(ds.attrs["outcome_message"], width=140)
    return (
        f"multiring thin film: {scene}, {ds.attrs['scene_friction']} friction\n"
        f"angle = {model.angle}, evaporation = {model.evaporation}, cut-off height = {model.cutoff_height:g} $R_0$,"
        f" {ds.sizes['cell']} cells\n{outcome}"
    )
