"""The result of a thin-film run as an xarray Dataset with the names of the reduced model."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from reduced.contract import (
    STATE_ATTRS,
    make_dataset,
    netcdf_safe,
    outcome_attrs,
    provenance_attrs,
)
from reduced.contract import series_attrs as attrs_of

from . import kernels
from .film import ThinFilmPDE, friction_of
from .record import RunRecord

MODEL_NAME = "thinfilm"
MODEL_TITLE = "axisymmetric thin-film (lubrication) drop with a two-state contact line"
#: the packages whose versions a result records
RECORDED_PACKAGES = ("numpy", "numba", "scipy", "xarray", "py-pde")


def deposit_density(record: RunRecord, film: ThinFilmPDE, final_state) -> tuple[np.ndarray, np.ndarray]:
    """Solute on the substrate per unit area, on a fixed radial grid of n_cells bins.

    The solute laid during the run is where the solver's system laid it
    (`thinfilm.film_system.FilmSystem.record_until`: the growth of the deposited solute,
    D + sum f_i m_i, along the paths of the dry edges that laid it). The closed-form end:
    what the film still holds in its wet parts when the run ends (every cell thinner than
    twice the cut-off, or V = volume_end) dries where it is, each cell's share spread
    evenly over the wet part of its annulus (`thinfilm.kernels.lay_in_place`; the dry
    shares were laid already); `final_state` None (a failed run) leaves it out. Returns
    the bin edges (R0) and the density (fraction of the initial mass per R0^2).
    """
    edges = record.substrate_edges
    mass = record.substrate.copy()
    if final_state is not None:
        no_ledger = np.zeros((film.n, 1, 3)), np.zeros(film.n, dtype=np.int64)
        kernels.lay_in_place(
            mass, final_state[: film.nz], film.cell_factor, film.xi_face, final_state[film.i_radius], film.cutoff, True,
            *no_ledger,
        )  # fmt: skip
    ring_area = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    return edges, mass / ring_area


def build_dataset(record: RunRecord, film: ThinFilmPDE) -> xr.Dataset:
    """Time series, profiles, diagnostics and the deposit of a run's `RunRecord`.

    Dimensions ``t`` (output samples; two at every stick/slip switch, as in the reduced
    model), ``cell`` (coordinate ``xi``, cell centres of the mapped coordinate r/R, and
    ``r`` on (t, cell)), ``face`` (coordinate ``xi_face``, interior faces) and ``bin``
    (coordinate ``r_deposit``, substrate bins). Variables shared with the reduced model:
    ``contact_radius``, ``contact_angle`` (the angle that drives the line), ``volume``,
    ``height``, ``deposited_fraction``, ``state``. Own variables: ``film_height``,
    ``concentration``; the three angle measures
    ``contact_angle_volume``, ``contact_angle_fit``, ``contact_angle_local``; the
    deviation of the film from the parabola of the same volume and radius
    (``profile_deviation_max``, ``profile_deviation_l2``, relative to its height); the
    film's velocity ``film_velocity`` on the faces, the velocity of Eq. 11
    ``eq11_velocity`` and their relative RMS difference ``velocity_deviation`` over
    xi <= 0.9; the conservation errors; and ``deposit`` on ``bin``.

    The attributes start with the provenance every model records
    (`reduced.contract.provenance_attrs`), then the model choices (``film_*``), the
    numerics (``numerics_*``), the outcome (``outcome``, ``outcome_name``,
    ``outcome_message``, `reduced.contract.outcome_attrs`) and the run's counters.
    """
    ys = np.asarray(record.y)
    states = np.asarray(record.state, dtype=np.int8)
    radius, volume, h, conc = film_profiles(film, ys)
    angles = contact_angles(film, ys)
    dev_max, dev_l2 = profile_deviation(film, h, radius, volume)
    velocity, eq11, vel_dev = film_velocities(film, record, ys, states)
    volume_error, solute_error = conservation_errors(film, ys, volume)
    edges, density = deposit_density(record, film, ys[-1] if record.succeeded else None)

    def var(dims, values, units, long_name):
        return (dims, values, {"units": units, "long_name": long_name})

    data_vars = {
        **shared_variables(record.model, ys, states, film, radius, volume, h, angles),
        "film_height": var(("t", "cell"), h, "R0", "film height h(r, t), cell mean"),
        "concentration": var(("t", "cell"), conc, "1", "depth-averaged solute concentration / initial"),
        "profile_deviation_max": var(("t",), dev_max, "1", "max |h - parabola| / parabola height"),
        "profile_deviation_l2": var(("t",), dev_l2, "1", "L2 norm of h - parabola relative to the parabola"),
        "film_velocity": var(("t", "face"), velocity, "R0/tau_ev", "depth-averaged film velocity q/h"),
        "eq11_velocity": var(("t", "face"), eq11, "R0/tau_ev", "velocity of Eq. 11, r (R'/R - V'/4V)"),
        "velocity_deviation": var(("t",), vel_dev, "1", "RMS(film velocity - Eq. 11) / max |Eq. 11| over xi <= 0.9"),
        "volume_error": var(("t",), volume_error, "1", "|V + evaporated - 1|, liquid volume conservation"),
        "solute_error": var(("t",), solute_error, "1", "|solute in liquid + deposited - 1|"),
        "deposit": var(("bin",), density, "R0^-2", "solute deposited per unit area, fraction of the initial mass"),
    }
    attrs = {
        **run_attrs(record),
        "max_volume_error": float(volume_error.max()),
        "max_solute_error": float(solute_error.max()),
    }
    return make_dataset(data_vars, coordinates(film, record.t, radius, edges), netcdf_safe(attrs))


def film_profiles(film: ThinFilmPDE, ys: np.ndarray):
    """Contact radius (R0), volume (V0), cell heights (R0) and concentrations of the samples."""
    radius = ys[:, film.i_radius]
    volume = ys[:, film.sl_w].sum(axis=1)
    h = ys[:, film.sl_w] * film.cell_factor / radius[:, None] ** 2
    conc = np.zeros_like(h)
    conc[:, :-1] = ys[:, film.sl_m] / ys[:, 0 : film.nz - 1 : 2]
    return radius, volume, h, conc


def contact_angles(film: ThinFilmPDE, ys: np.ndarray) -> dict:
    """The three angle measures (rad) of the samples, by name (`ThinFilmModel.angle`)."""
    return {
        "volume": np.array([film.angle_volume(y) for y in ys]),
        "fit": np.array([film.angle_fit(y) for y in ys]),
        "local": np.array([film.angle_local(y) for y in ys]),
    }


def profile_deviation(film: ThinFilmPDE, h, radius, volume):
    """Max and L2 deviation of the film from the parabola of the same volume and radius,
    relative to its height (averaged over the cells like h)."""
    top = 2.0 * volume * film.v0 / (math.pi * radius**2)
    parabola = top[:, None] * film.parabola_shape[None, :]
    dev = h - parabola
    dev_max = np.max(np.abs(dev), axis=1) / top
    dev_l2 = np.sqrt((dev**2 @ film.area) / (parabola**2 @ film.area))
    return dev_max, dev_l2


def film_velocities(film: ThinFilmPDE, record: RunRecord, ys: np.ndarray, states: np.ndarray):
    """The film's depth-averaged velocity on the interior faces, Eq. 11's (dV/dt = -R)
    and their RMS difference over xi <= 0.9 relative to Eq. 11's largest (R0/tau_ev)."""
    n_t = ys.shape[0]
    velocity = np.empty((n_t, film.n - 1))
    eq11 = np.empty((n_t, film.n - 1))
    xf = film.xi_face[1:-1]
    for k, y in enumerate(ys):
        k_cl = friction_of(record.scene, int(states[k]))
        velocity[k] = film.film_velocity(y, k_cl, record.ydot[k])
        speed = film.line_speed(y, k_cl)[0]
        eq11[k] = xf * (speed + y[film.i_radius] ** 2 / (4.0 * y[film.i_volume]))
    inner = xf <= 0.9
    scale = np.max(np.abs(eq11[:, inner]), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        deviation = np.sqrt(np.mean((velocity[:, inner] - eq11[:, inner]) ** 2, axis=1)) / scale
    return velocity, eq11, deviation


def conservation_errors(film: ThinFilmPDE, ys: np.ndarray, volume):
    """|V + evaporated - 1| and |solute in the liquid + deposited - 1| of the samples."""
    volume_error = np.abs(volume + ys[:, film.i_evaporated] - 1.0)
    solute_error = np.abs(ys[:, film.sl_m].sum(axis=1) + ys[:, film.i_deposit] - 1.0)
    return volume_error, solute_error


def shared_variables(model, ys, states, film: ThinFilmPDE, radius, volume, h, angles) -> dict:
    """The variables both models give, with the reduced model's names, units and attributes,
    and the three angle measures."""

    def series(name, values):
        return (("t",), values, attrs_of(name))

    def angle(values, long_name):
        return (("t",), values, {"units": "rad", "long_name": long_name})

    return {
        "contact_radius": series("contact_radius", radius),
        "contact_angle": series("contact_angle", angles[model.angle]),
        "volume": series("volume", volume),
        # h = a + b xi^2 through the two inner cells, at xi = 0
        "height": series("height", (9.0 * h[:, 0] - h[:, 1]) / 8.0),
        "deposited_fraction": series("deposited_fraction", np.array([film.deposited(y) for y in ys])),
        "state": (("t",), states, dict(STATE_ATTRS)),
        "contact_angle_volume": angle(angles["volume"], "apparent angle theta_0 V / R^3 (Eq. 2)"),
        "contact_angle_fit": angle(angles["fit"], "angle of the parabola fitted to the interior"),
        "contact_angle_local": angle(angles["local"], "slope of the film at the line"),
    }


def coordinates(film: ThinFilmPDE, t, radius, edges) -> dict:
    """Time, the mapped cell centres and faces, the radius of each cell, the substrate bins."""
    return {
        "time": (("t",), np.asarray(t), attrs_of("time")),
        "xi": (("cell",), film.xi, {"units": "1", "long_name": "mapped radius r/R(t), cell centres"}),
        "xi_face": (("face",), film.xi_face[1:-1], {"units": "1", "long_name": "mapped radius r/R(t), cell faces"}),
        "r": (("t", "cell"), film.xi[None, :] * radius[:, None], {"units": "R0", "long_name": "radius r"}),
        "r_deposit": (
            ("bin",),
            0.5 * (edges[1:] + edges[:-1]),
            {"units": "R0", "long_name": "radius on the substrate, bin centres"},
        ),
    }


def run_attrs(record: RunRecord) -> dict:
    """Provenance, model, numerics, outcome and counters of the run, as attributes."""
    return {
        **provenance_attrs(MODEL_NAME, MODEL_TITLE, record.scene, RECORDED_PACKAGES),
        **record.model.as_attrs(),
        **record.numerics.as_attrs(),
        **outcome_attrs(record.outcome, record.message),
        "steps": record.steps,
        "rejected_steps": record.rejected_steps,
        "switching_events": record.switching_events,
        "wall_time": record.wall_time,
    }
