"""The report of one drop: its rings in SI, the thin film on the same drop, and what the paper leaves open.

`build_drop_report(drop, out)` writes ``index.html`` with: the drop and where each of its
properties came from; its rings in SI units and the figure of its run; the thin film run on
the same scene, ring by ring beside the reduced model (where the two agree within
`RING_TOLERANCE` the reduced model is trusted for this drop); and the rings again with the
parameters the paper leaves open changed (the cut-off length epsilon, so C, and the stick
friction alpha), so a reader sees how much the answer depends on them. ``drop.nc``,
``rings_si.nc`` and ``film.nc`` hold the data.
"""

from __future__ import annotations

import math
import pathlib
import time
import warnings

import numpy as np

import thinfilm
from reduced import PhysicalDrop, deposit_profile, ring_table, to_physical
from reduced.contract import write_netcdf
from reduced.plotting import plot_run, pyplot
from reduced.theory import CreepWarning
from reduced.units import format_length, format_time

from .. import agreement
from . import html, page
from .settings import RING_TOLERANCE

#: the cut-off lengths (m) the open-parameter table tries, beside the drop's own
CUTOFF_LENGTHS = (1e-10, 1e-9, 1e-8)
#: the stick frictions the open-parameter table tries (inf: the line pins truly)
ALPHAS = (math.inf, 1e6, 1e4)
#: how many of the outermost rings the film comparison reads
COMPARED_RINGS = 6


def _visible(rings) -> np.ndarray:
    return rings["radius_pin"].values[rings["visible"].values == 1]


def _r_s_text(rings, radius: float) -> str:
    r_s = float(rings["innermost_ring_radius"])
    if not math.isfinite(r_s):
        return "none (no visible ring)"
    if rings.attrs.get("innermost_ring_below_particle_size"):
        return f"below the particle size ({format_length(rings.attrs['particle_size_m'])})"
    return format_length(r_s * radius)


def _properties(drop: PhysicalDrop) -> list[tuple]:
    sources = drop.sources
    rows = [
        ("contact radius R0", format_length(drop.radius), "given"),
        (
            "angles theta_0, theta_e, theta_R",
            ", ".join(f"{math.degrees(a):.3g} deg" for a in (drop.theta_0, drop.theta_e, drop.theta_r)),
            "given",
        ),  # fmt: skip
        ("density", f"{drop.density:.5g} kg/m^3", sources["density"]),
        ("viscosity", f"{1e3 * drop.viscosity:.5g} mPa s", sources["viscosity"]),
        ("surface tension", f"{1e3 * drop.surface_tension:.5g} mN/m", sources["surface_tension"]),
        ("cut-off length epsilon", format_length(drop.cutoff_length), sources["cutoff_length"]),
        (
            "initial evaporation rate",
            f"{drop.volume / drop.evaporation_time:.4g} m^3/s",
            sources.get("evaporation_rate", "given" if drop.drying_time is None else "from the drying time given"),
        ),
        ("k_ev = tau_re / tau_ev", f"{drop.k_ev:.4g}", "derived"),
        ("C = ln(R0 / 2 epsilon) - 1", f"{drop.C:.4g}", "derived"),
        ("stick friction alpha", f"{drop.alpha:g}", "given" if math.isfinite(drop.alpha) else "pinned truly (default)"),
    ]
    if drop.particles is not None:
        p = drop.particles
        rows.append(("particles", f"{format_length(p.size)}, volume fraction {p.volume_fraction:.4g}", "given"))
    return rows


def _ring_rows(rings, drop: PhysicalDrop) -> list[tuple]:
    r0, tau = drop.radius, drop.evaporation_time
    rows = []
    for i in np.flatnonzero(rings["visible"].values == 1):
        rows.append(
            (
                len(rows) + 1,
                format_length(float(rings.radius_pin[i]) * r0),
                format_length(float(rings.radius_depin[i]) * r0),
                format_time(float(rings.time_pin[i]) * tau),
                format_time(float(rings.time_depin[i]) * tau),
                f"{100 * float(rings.solute_fraction[i]):.3g} %",
            )
        )
    return rows


def _open_parameters(drop: PhysicalDrop) -> list[tuple]:
    """Ring count, first spacing and R_S with epsilon and alpha changed, one at a time."""
    rows = []
    changes = [("cutoff_length", e) for e in CUTOFF_LENGTHS] + [("alpha", a) for a in ALPHAS]
    for name, value in changes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CreepWarning)  # a creeping line is the point of the row
            other = drop.replace(**{name: value})
            rings = other.ring_table(other.simulate())
        visible = _visible(rings)
        spacing = format_length((visible[0] - visible[1]) * drop.radius) if visible.size >= 2 else "-"
        shown = format_length(value) if name == "cutoff_length" else f"{value:g}"
        rows.append((f"{name.replace('_', ' ')} = {shown}", f"{other.C:.3g}", int(rings.ring_count), spacing,
                     _r_s_text(rings, drop.radius)))  # fmt: skip
    return rows


def film_error(drop: PhysicalDrop, radii: np.ndarray, cells: int) -> np.ndarray:
    """The estimated error (R0) of the thin film's visible ring radii `radii` on `cells`: their
    difference from the film one level coarser (`agreement.coarser_level`); NaN where that
    film laid no such ring or failed."""
    coarse = agreement.coarser_level(cells, {})
    out = np.full(radii.size, np.nan)
    try:
        coarser = _visible(ring_table(thinfilm.simulate(drop.scene(), progress=False, **coarse)))
    except thinfilm.ThinFilmError:
        return out
    n = min(radii.size, coarser.size)
    out[:n] = np.abs(radii[:n] - coarser[:n])
    return out


def _difference_cell(difference: float, error: float) -> str:
    """A relative ring difference with the film's relative error; marked where it is within that error."""
    if difference == 0.0 and error == 0.0:  # the first ring: both models pin at R0
        return "0 (both at R0)"
    text = f"{difference:.2g} \u00b1 {error:.1g}" if math.isfinite(error) else f"{difference:.2g}"
    return text if not difference <= error else text + " (within the film's error)"


def build_drop_report(drop: PhysicalDrop, out, quick: bool = False) -> pathlib.Path:
    """Write the report of `drop` (see the module docstring) into `out`; returns the page's path."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    ds = drop.simulate()
    rings = drop.ring_table(ds)
    profile = deposit_profile(ds, np.linspace(0.0, 1.0, 401))
    write_netcdf(ds, out / "drop.nc")
    write_netcdf(to_physical(rings), out / "rings_si.nc")
    fig = plot_run(ds, rings, profile, units="si")
    fig.savefig(out / "drop.png", dpi=100)
    pyplot().close(fig)

    cells = 50 if quick else 100
    film = thinfilm.simulate(drop.scene(), n_cells=cells, progress=False).assign_attrs(drop.as_attrs())
    write_netcdf(film, out / "film.nc")
    film_rings = ring_table(film)
    ours, theirs = _visible(ring_table(ds)), _visible(film_rings)
    n = min(COMPARED_RINGS, ours.size, theirs.size)
    error = film_error(drop, theirs[:n], cells) / ours[:n]
    difference = float(np.max(np.abs(theirs[:n] - ours[:n]) / ours[:n])) if n else math.nan
    compare = [(i + 1, format_length(ours[i] * drop.radius), format_length(theirs[i] * drop.radius),
                _difference_cell(abs(theirs[i] - ours[i]) / ours[i], error[i])) for i in range(n)]  # fmt: skip
    trusted = n > 0 and difference <= RING_TOLERANCE
    largest_error = f"{np.nanmax(error):.1g}" if np.isfinite(error).any() else "not estimated"
    verdict = (
        f"on this drop the thin film ({cells} cells; its estimated error of these rings up to {largest_error},"
        f" relative) and the reduced model place the {n} outermost rings within"
        f" {difference:.2g} of each other (relative), below the report's {RING_TOLERANCE:g}: the reduced model is"
        " trusted for it"
        if trusted
        else f"on this drop the thin film ({cells} cells) and the reduced model differ by {difference:.2g} (relative)"
        f" on the {n} outermost rings, above the report's {RING_TOLERANCE:g}: read the reduced model's rings as"
        " approximate"
        if n
        else "the two models do not both give rings on this drop: compare them on its figure"
    )
    body = [
        f"<h1>multiring report of one drop{' (quick mode)' if quick else ''}</h1>",
        f"<p>{html.escape(str(drop.scene()))}</p>",
        html.heading("1. The drop and where its numbers come from", "drop"),
        html.table(("quantity", "value", "source"), _properties(drop)),
        html.heading("2. Its rings", "rings"),
        f"<p>{int(rings.ring_count)} visible rings of {int(rings.stick_phase_count)} stick phases"
        f" ({html.escape(rings.attrs['ring_rule'])}); R_S {html.escape(_r_s_text(rings, drop.radius))};"
        f" the drop dries in {format_time(float(ds.time[-1]) * drop.evaporation_time)}.</p>",
        html.table(("ring", "R_pin", "R_depin", "t_pin", "t_depin", "solute"), _ring_rows(rings, drop)),
        html.figure("drop.png", "the drop's contact line, contact angle, deposit profile and top view, in SI units"),
        html.heading("3. Is the reduced model trusted for it: the thin film on the same drop", "film"),
        f"<p>The film's estimated error of each ring (after the '\u00b1') is its difference from the film at"
        f" {cells // 2} cells and four times the tolerance; a difference within it is one the film cannot"
        " resolve, not a difference of the models.</p>",
        html.table(("ring", "reduced model R_pin", "thin film R_pin", "relative difference"), compare),
        html.conclusion(verdict),
        html.heading("4. What the paper leaves open, and how much the rings depend on it", "open"),
        "<p>The paper gives no value of the molecular cut-off length epsilon (so C) nor of the stick friction"
        " alpha; the rings with each changed (one at a time, the rest as above):</p>",
        html.table(("changed", "C", "visible rings", "first spacing", "R_S"), _open_parameters(drop)),
        f"<p>Computed in {time.perf_counter() - start:.3g} s.</p>",
        html.table(("package", "version"), list(page.versions().items())),
    ]
    path = out / "index.html"
    path.write_text(
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>multiring: one drop</title>"
        f"<style>{page.STYLE}</style></head><body>{''.join(body)}</body></html>"
    )
    return path
