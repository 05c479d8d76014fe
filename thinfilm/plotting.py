"""The figure of a thin-film run: profiles, R(t), theta(t) and the deposit.

The only module of the thin film that uses matplotlib, and only inside `plot_run`, so that
``import thinfilm`` does not load it.
"""

from __future__ import annotations

import textwrap

import numpy as np

from reduced.contract import at_time
from reduced.contract.labels import figure_units, format_length, r_s_label, scene_title, si_scene_title

from .model import ThinFilmModel


def plot_run(ds, path=None, n_profiles: int = 8, reduced=None, reduced_deposit=None, rings=None, units="paper"):
    """Profiles h(r) at a few times, R(t), the three contact angles and the deposit of a run.

    The title names the scene, the model choices and the grid (`figure_title`). With
    `reduced` (a reduced-model Dataset of the same scene, in the shared result schema) the
    reduced model is drawn over the film, dashed: its parabola at the profiles' times, R(t),
    theta(t) and, with `reduced_deposit` (its deposit profile, a DataArray over ``r`` with a
    ``radius`` coordinate), its deposit. With `rings` (the film's ring table) R_S is marked on
    the deposit. `units` "paper" draws r/R0, t/tau_ev and radians; "si" (a drop's run, which
    records its scales ``scale_*``) mm or um, s or min and degrees. Returns the matplotlib
    Figure; writes it to `path` if given.
    """
    si, k, labels = figure_units(ds.attrs, units)
    # imported here: matplotlib costs ~0.5 s, and only a figure needs it
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    fig.suptitle(figure_title(ds, si), fontsize=9)
    time = ds["time"].values
    t_shown = time * k["t"]
    overlay = dict(color="k", ls="--", lw=1.0)
    ax = axes[0, 0]
    for i, j in enumerate(np.unique(np.linspace(0, time.size - 1, n_profiles).astype(int))):
        ax.plot(
            ds["r"].values[j] * k["R"], ds["film_height"].values[j] * k["R"], color=f"C{i}", label=f"{t_shown[j]:.4g}"
        )
        if reduced is not None:
            sample = at_time(reduced, time[j])
            radius, height = float(sample["contact_radius"]), float(sample["height"])
            r = np.linspace(0.0, radius, 60)
            ax.plot(r * k["R"], height * (1 - (r / radius) ** 2) * k["R"], color=f"C{i}", ls="--", lw=0.8)
    if reduced is not None:
        ax.plot([], [], **overlay, label="reduced (parabola)")
    ax.set(xlabel=labels["r"], ylabel=labels["h"], title="Film height")
    ax.legend(fontsize="small", title=labels["t"].replace("time ", ""), title_fontsize="small")
    ax = axes[0, 1]
    ax.plot(t_shown, ds["contact_radius"].values * k["R"], color="C0", label="thin film")
    if reduced is not None:
        ax.plot(
            reduced["time"].values * k["t"], reduced["contact_radius"].values * k["R"], **overlay, label="reduced model"
        )
    ax.set(xlabel=labels["t"], ylabel=labels["R"], title="Contact line")
    ax.legend(fontsize="small", loc="lower left")
    ax = axes[1, 0]
    for name, label in (
        ("contact_angle_volume", "thin film: apparent (volume)"),
        ("contact_angle_fit", "thin film: fitted parabola"),
        ("contact_angle_local", "thin film: local slope"),
    ):
        ax.plot(t_shown, ds[name].values * k["theta"], label=label)
    if reduced is not None:
        ax.plot(
            reduced["time"].values * k["t"],
            reduced["contact_angle"].values * k["theta"],
            **overlay,
            label="reduced model",
        )
    ax.axhline(ds.attrs["scene_theta_r"] * k["theta"], color="0.5", lw=0.8, ls=":", label=r"$\theta_R$")
    ax.set(xlabel=labels["t"], ylabel=labels["theta"], title="Contact angle")
    ax.legend(fontsize="small", loc="lower left")
    ax = axes[1, 1]
    per_area = k["R"] ** 2
    ax.plot(ds["r_deposit"].values * k["R"], ds["deposit"].values / per_area, color="C0", label="thin film")
    if reduced_deposit is not None:
        ax.step(
            reduced_deposit["radius"].values * k["R"],
            reduced_deposit.values / per_area,
            where="mid",
            **overlay,
            label="reduced model",
        )
    if rings is not None and np.isfinite(float(rings["innermost_ring_radius"])):
        ax.axvline(
            float(rings["innermost_ring_radius"]) * k["R"],
            color="C3",
            ls=":",
            lw=1,
            label=r_s_label(rings, ds.attrs, si, "thin film's "),
        )
    ax.set(xlabel=labels["r"], ylabel=labels["mu"], title="Deposit (annulus means)", yscale="log")
    positive = ds["deposit"].values[ds["deposit"].values > 0] / per_area
    if positive.size:  # the reduced model's empty centre would stretch the axis to 1e-300
        ax.set_ylim(bottom=positive.min() / 10)
    ax.legend(fontsize="small", loc="lower center")
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def figure_title(ds, si: bool = False) -> str:
    """The figure's title: the scene (with the symbols of the reduced model's figures; a drop's
    radius and angles in SI with `si`), the model choices, the grid and the outcome, from the
    dataset's attributes."""
    scene = si_scene_title(ds.attrs) if si else scene_title(ds.attrs)
    model = ThinFilmModel.from_attrs(ds.attrs)
    outcome = textwrap.fill(ds.attrs["outcome_message"], width=140)
    cutoff = (
        format_length(model.cutoff_height * float(ds.attrs["scale_R0_m"])) if si else f"{model.cutoff_height:g} $R_0$"
    )
    return (
        f"multiring thin film: {scene}, {ds.attrs['scene_friction']} friction\n"
        f"angle = {model.angle}, evaporation = {model.evaporation}, cut-off height = {cutoff},"
        f" {ds.sizes['cell']} cells\n{outcome}"
    )
