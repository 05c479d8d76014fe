"""Section 6: from a deposit back to the drop: how well the rings determine theta_R and C k_ev."""

from __future__ import annotations

import numpy as np
import xarray as xr

from reduced.plotting import pyplot

from .. import fit_methods
from . import html
from .progress import stage, update
from .settings import ReportSettings

TITLE = "6. From a deposit back to the drop: what the rings determine"
ANCHOR = "fit"
#: the map's two panels: the variable, its "only a bound" flag and the title
PANELS = (
    ("theta_r_relative_halfwidth", "theta_r_open", r"$\theta_R$: half-width of the 95 % interval / $\theta_R$"),
    ("c_k_ev_decades", "c_k_ev_open", r"$C k_{ev}$: width of the 95 % interval (decades)"),
)


def fit_steps(settings: ReportSettings) -> int:
    """The fits `compute_fit` makes (its share of the report's progress bar)."""
    return len(settings.fit_rings) * len(settings.fit_sigmas) + len(settings.fit_coverage)


def _coverage_variables(settings: ReportSettings, bar) -> dict:
    """`fit_methods.coverage` for each (rings, sigma, level) of the settings (dim ``check``)."""
    results = []
    for rings, sigma, level in settings.fit_coverage:
        results.append(fit_methods.coverage(fit_methods.MAP_SCENE, rings=rings, sigma=sigma, level=level))
        update(bar)
    if not results:
        return {}

    def column(key, dtype=float):
        return np.array([r[key] for r in results], dtype=dtype)

    check = ("check",)
    return {
        "coverage_rings": (check, column("rings", int), {"units": "1", "long_name": "rings fitted"}),
        "coverage_sigma": (check, column("sigma"), {"units": "R0", "long_name": "noise on each radius"}),
        "coverage_level": (check, column("level"), {"units": "1", "long_name": "nominal confidence level"}),
        "coverage_theta_r": (check, column("theta_r"), {"units": "1", "long_name": "intervals holding theta_R"}),
        "coverage_c_k_ev": (check, column("c_k_ev"), {"units": "1", "long_name": "intervals holding C k_ev"}),
        "coverage_binomial_error": (check, column("binomial_error"), {"units": "1", "long_name": "of the level"}),
        "coverage_refused": (check, column("refused", int), {"units": "1", "long_name": "draws the model refused"}),
        "coverage_draws": (check, column("draws", int), {"units": "1", "long_name": "noisy ring sets per check"}),
    }


def compute_fit(settings: ReportSettings, progress=None) -> xr.Dataset:
    """The identifiability map (`fit_methods.identifiability_map`) of the Fig. 2 scene over
    (rings, sigma), the coverage checks of the settings (``coverage_*``, dim ``check``) and
    the ratios the conclusion reads."""
    bar = stage(progress, "identifiability map", fit_steps(settings), "fits")
    imap = fit_methods.identifiability_map(fit_methods.MAP_SCENE, settings.fit_rings, settings.fit_sigmas, progress=bar)
    width = imap.theta_r_relative_halfwidth.values
    scalars = {
        "fit_seconds_median": ((), float(np.median(imap.fit_seconds.values)), {"units": "s", "long_name": (
            "median wall time of one fit")}),
        "width_by_sigma": ((), float(np.nanmedian(width[:, -1] / width[:, 0])), {"units": "1", "long_name": (
            "theta_R interval width, largest sigma over smallest (median over ring counts)")}),
        "width_by_rings": ((), float(np.nanmedian(width[0, :] / width[-1, :])), {"units": "1", "long_name": (
            "theta_R interval width, fewest rings over most (median over sigmas)")}),
    }  # fmt: skip
    return imap.assign(scalars).assign(_coverage_variables(settings, bar))


# ----------------------------------------------------------------------------- draw
def draw_fit_identifiability(ds: xr.Dataset):
    """Both interval widths over (sigma, rings), each cell labelled, bounds hatched."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    x = np.arange(ds.sizes["sigma"])
    y = np.arange(ds.sizes["rings"])
    for ax, (name, open_name, title) in zip(axes, PANELS):
        values = ds[name].values
        shown = np.log10(np.where(values > 0, values, np.nan))
        mesh = ax.pcolormesh(x, y, shown, cmap="viridis", shading="nearest", vmin=-3, vmax=1)
        fig.colorbar(mesh, ax=ax, label=r"$\log_{10}$ of the value in the cell")
        for i in y:
            for j in x:
                bound = bool(ds[open_name].values[i, j])
                if bound:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", ec="w", lw=0))
                text = "bound" if bound else f"{values[i, j]:.2g}"
                ax.text(j, i, text, ha="center", va="center", color="w", fontsize=8)
        ax.set_xticks(x, [f"{s:g}" for s in ds.sigma.values])
        ax.set_yticks(y, [str(n) for n in ds.rings.values])
        ax.set(xlabel=r"radius uncertainty $\sigma$ ($R_0$)", ylabel="visible rings (outermost n)")
        ax.set_title(title, fontsize="medium")
    return fig


def draw_fit(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 6."""
    return {"fit_identifiability": draw_fit_identifiability(ds)}


# ----------------------------------------------------------------------------- html
def identifiability_sentence(imap: xr.Dataset) -> str:
    """What the identifiability map says, in one sentence with its numbers."""
    parts = []
    for j in (0, imap.sizes["sigma"] - 1):
        sigma = float(imap.sigma.values[j])
        closed = (imap.theta_r_open.values[:, j] == 0) & (imap.c_k_ev_open.values[:, j] == 0)
        if closed.any():
            i = int(np.flatnonzero(closed)[0])
            parts.append(
                f"at sigma = {sigma:g} R0, {int(imap.rings.values[i])} rings give theta_R to "
                f"+-{100 * float(imap.theta_r_relative_halfwidth.values[i, j]):.2g} % and C k_ev to "
                f"{float(imap.c_k_ev_decades.values[i, j]):.2g} decades"
            )
        else:
            parts.append(f"at sigma = {sigma:g} R0 even {int(imap.rings.values[-1])} rings give only bounds")
    fewest = int(imap.rings.values[0])
    bound = bool(imap.theta_r_open.values[0].any() or imap.c_k_ev_open.values[0].any())
    tail = (
        f"; with {fewest} rings some intervals stay open (bounds only)"
        if bound
        else f"; even {fewest} rings close both"
    )
    text = ", and ".join(dict.fromkeys(parts)) + tail + "."
    return text[0].upper() + text[1:]


def _map_table(ds: xr.Dataset) -> str:
    rows = []
    for i, n in enumerate(ds.rings.values):
        for j, s in enumerate(ds.sigma.values):
            tr = (ds.theta_r_lower.values[i, j], ds.theta_r_upper.values[i, j])
            ck = (ds.c_k_ev_lower.values[i, j], ds.c_k_ev_upper.values[i, j])
            rows.append(
                [
                    n,
                    f"{s:g}",
                    f"[{tr[0]:.4g}, {tr[1]:.4g}]" + (" (bound)" if ds.theta_r_open.values[i, j] else ""),
                    f"[{ck[0]:.3g}, {ck[1]:.3g}]" + (" (bound)" if ds.c_k_ev_open.values[i, j] else ""),
                    int(ds.model_runs.values[i, j]),
                    f"{ds.fit_seconds.values[i, j]:.2f}",
                ]
            )
    return html.table(["rings", "sigma (R0)", "theta_R", "C k_ev", "model runs", "seconds"], rows)


def _coverage_part(ds: xr.Dataset) -> str:
    if "coverage_rings" not in ds:
        return "<p>The coverage of the intervals over noisy ring sets is checked in the full report and the tests.</p>"
    rows = [
        [
            int(ds.coverage_rings[k]),
            f"{float(ds.coverage_sigma[k]):g}",
            f"{100 * float(ds.coverage_level[k]):g} %",
            f"{100 * float(ds.coverage_theta_r[k]):.0f} %",
            f"{100 * float(ds.coverage_c_k_ev[k]):.0f} %",
            f"+- {100 * float(ds.coverage_binomial_error[k]):.0f} %",
            int(ds.coverage_refused[k]),
        ]
        for k in range(ds.sizes["check"])
    ]
    return (
        f"<p>Coverage over {int(ds.coverage_draws[-1])} noisy ring sets per row (Gaussian noise of sigma on each "
        "radius): the fraction of intervals that hold the truth, against the nominal level and its binomial error. "
        "With few rings the likelihood is a long curved valley (theta_R and C k_ev trade off) and the "
        "chi2 approximation of the profile threshold fails: the fit says so in its identifiability "
        "message.</p>" + html.table(["rings", "sigma (R0)", "level", "theta_R covered", "C k_ev covered", "+-",
                                     "refused"], rows)
    )  # fmt: skip


def _conclusion(ds: xr.Dataset) -> str:
    by_sigma, by_rings = float(ds.width_by_sigma), float(ds.width_by_rings)
    driver = (
        "their uncertainty more than by their number"
        if by_sigma > by_rings
        else "their number more than by their uncertainty"
    )
    finding = identifiability_sentence(ds)
    return (
        f"What the rings determine is set by {driver} (theta_R's interval widens {by_sigma:.2g} times over the "
        f"sigma range, {by_rings:.2g} times from the most rings to the fewest): {finding[0].lower()}{finding[1:]}"
    )


def html_fit(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 6 as HTML: the identifiability map, its table, the coverage and what follows."""
    scene = fit_methods.MAP_SCENE
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            "<p><code>reduced.fit_rings</code> estimates theta_R and C k_ev from ring radii (C and k_ev enter the "
            "reduced equations only as their product) with profile-likelihood intervals. The map fits the exact "
            f"outermost n rings of the Fig. 2 scene ({html.escape(str(scene))}; C k_ev = "
            f"{ds.attrs['c_k_ev']:g}) known to +- sigma, alpha given: the noise-free data set, whose intervals are "
            "the typical ones of noisy data. Hatched: only a bound (the profile stays below the threshold to the "
            "search limit).</p>",
            html.figure(
                figure_paths["fit_identifiability"],
                "Identifiability map: how well n rings known to +- sigma determine theta_R and C k_ev (Fig. 2 scene, "
                f"alpha = 100 given, 95 % profile-likelihood intervals of the noise-free rings). "
                f"{identifiability_sentence(ds)}",
            ),
            _map_table(ds),
            _coverage_part(ds),
            html.conclusion(_conclusion(ds)),
        ]
    )


def findings_fit(ds: xr.Dataset) -> dict:
    """The conclusion section 6 adds to the page's opening list."""
    finding = identifiability_sentence(ds)
    return {"fit": f"From a deposit back to the drop: {finding[0].lower()}{finding[1:]}"}


def numbers_fit(ds: xr.Dataset) -> dict:
    """The report's numbers from section 6."""
    out = {"fit_seconds_median": float(ds.fit_seconds_median)}
    for k in range(ds.sizes.get("check", 0)):
        rings, sigma, level = int(ds.coverage_rings[k]), float(ds.coverage_sigma[k]), float(ds.coverage_level[k])
        out[f"fit_coverage_{rings}_{sigma:g}_{level:g}"] = (float(ds.coverage_theta_r[k]), float(ds.coverage_c_k_ev[k]))
    return out
