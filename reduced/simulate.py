"""`simulate`: one run of the reduced model, returned as an xarray Dataset over time."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from . import _kernel, _layout, theory
from .contract import (
    STATE_ATTRS,
    Outcome,
    Scene,
    innermost_ring,
    make_dataset,
    outcome_attrs,
    provenance_attrs,
    series_attrs,
    stick_phases,
    visible_rings,
)
from .numerics import Numerics

MODEL_NAME = "reduced"
MODEL_TITLE = "Wu-Man-Doi Onsager model of a drying drop with stick-slip friction"
#: the packages whose versions a result records
RECORDED_PACKAGES = ("numpy", "numba", "xarray")


class SimulationError(RuntimeError):
    """A run that could not reach the end of drying.

    Attributes
    ----------
    dataset : xarray.Dataset
        Everything computed up to the failure, with the outcome in its attributes.
    time, contact_radius, volume : float
        Where the run stopped (paper units).
    """

    def __init__(self, message: str, dataset: xr.Dataset):
        super().__init__(message)
        self.dataset = dataset
        self.time = float(dataset["time"].values[-1])
        self.contact_radius = float(dataset["contact_radius"].values[-1])
        self.volume = float(dataset["volume"].values[-1])


def kernel_inputs(scene: Scene, numerics: Numerics) -> tuple[np.ndarray, np.ndarray]:
    """The parameter and numerics vectors of the compiled kernel."""
    p = np.empty(_layout.N_PARAMS)
    p[_layout.P_THETA0] = scene.theta_0
    p[_layout.P_THETAE2] = scene.theta_e**2
    p[_layout.P_LOG_THETA0] = math.log(scene.theta_0)
    p[_layout.P_LOG_THETAR] = math.log(scene.theta_r) if scene.theta_r > 0 else -math.inf
    p[_layout.P_B] = scene.capillary_speed / scene.theta_0
    p[_layout.P_W_STICK] = 0.0 if math.isinf(scene.alpha) else 1.0 / (1.0 + scene.alpha)
    p[_layout.P_ALPHA_INF] = float(math.isinf(scene.alpha))
    # alpha = 0 under the two-state rule: stick and slip obey the same law (k_cl = 0), so the
    # line never sticks; switching on the angle's turning points would only chatter
    # (thousands of "stick phases" of zero friction at small k_ev). It is solved as the
    # constant friction k_cl = 0, whose samples carry the constant-friction state code.
    two_state = scene.friction == "two-state" and scene.alpha > 0.0
    p[_layout.P_FRICTION] = 0.0 if two_state else 1.0
    q = np.empty(_layout.N_NUMERICS)
    q[_layout.Q_RTOL] = numerics.rtol
    q[_layout.Q_ATOL] = numerics.atol
    q[_layout.Q_MAX_STEP] = numerics.max_step
    q[_layout.Q_SIGMA_END] = -math.log(numerics.final_volume)
    q[_layout.Q_ACC_RTOL] = numerics.accumulation_rtol
    q[_layout.Q_MAX_STEPS] = numerics.max_steps
    q[_layout.Q_MAX_EVENTS] = numerics.max_events
    return p, q


def run_kernel(scene: Scene, numerics: Numerics | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The raw sample table and info vector of one run, without any Dataset wrapping.

    This is the entry point for code that runs many scenes (sweeps); see `_layout` for the
    column layout.
    """
    numerics = Numerics() if numerics is None else numerics
    if not isinstance(scene, Scene):
        raise TypeError(f"scene={scene!r} must be a reduced.Scene")
    if not isinstance(numerics, Numerics):
        raise TypeError(f"numerics={numerics!r} must be a reduced.Numerics (or give its fields as keywords)")
    table, info = _kernel.integrate(*kernel_inputs(scene, numerics))
    if Outcome(int(info[_layout.I_OUTCOME])).succeeded and invariant_error(scene, table) > 10.0 * numerics.rtol:
        info[_layout.I_OUTCOME] = Outcome.INVARIANT_BROKEN
    return table, info


def invariant_error(scene: Scene, table: np.ndarray) -> float:
    """How far a solution breaks the model's invariants: 0 for an exact one.

    With theta_0 <= theta_e the line only recedes (both terms of Eq. 9 are negative while
    theta < theta_e) and the angle never rises above theta_e (at theta = theta_e it falls).
    Returns the larger of the largest rise of ln R and of theta / theta_e - 1 beyond
    round-off (measured: 0 at every rtol <= 1e-6 over 150 random scenes; at rtol = 1e-2,
    rises of 0.2 in ln R and 7 % in theta broke 12 of 135 runs).
    """
    rho = table[:, _layout.COL_RHO]
    rise = float(np.max(np.diff(rho), initial=0.0))
    log_theta = math.log(scene.theta_0) - table[:, _layout.COL_SIGMA] - 3.0 * rho
    above = math.expm1(float(np.max(log_theta)) - math.log(scene.theta_e))
    return max(rise, above - 1e-12, 0.0)


def outcome_message(info: np.ndarray, table: np.ndarray) -> str:
    """A sentence saying how a run ended, and where."""
    outcome = Outcome(int(info[_layout.I_OUTCOME]))
    sigma, rho, time = table[-1, _layout.COL_SIGMA], table[-1, _layout.COL_RHO], table[-1, _layout.COL_TIME]
    where = f"at t={time:.6g}, V={math.exp(-sigma):.3g}, R={math.exp(rho):.6g}"
    if outcome is Outcome.COMPLETED:
        return f"completed: dried {where}"
    if outcome is Outcome.ACCUMULATED:
        return (
            f"completed: stick-slip switches accumulated at R_S={info[_layout.I_R_ACC]:.8g}"
            f" (t={info[_layout.I_T_ACC]:.6g}); the line slipped from there and dried {where}"
        )
    return (
        f"{outcome.message} after {int(info[_layout.I_STEPS])} steps and"
        f" {int(info[_layout.I_EVENTS])} switching events, {where}"
    )


def simulate(scene: Scene | None = None, numerics: Numerics | None = None, **options) -> xr.Dataset:
    """Integrate the reduced model (Eqs. 2, 3, 9, 10) from deposition to the end of drying.

    Parameters
    ----------
    scene : Scene, optional
        The drop; the default is the paper's Fig. 2 scene.
    numerics : Numerics, optional
        Integrator settings; keyword `options` override single fields of it
        (``simulate(scene, rtol=1e-12)``).

    Returns
    -------
    xarray.Dataset
        Over dim ``t``: coordinate ``time`` and variables ``contact_radius``,
        ``contact_angle``, ``volume``, ``height``, ``state``, ``deposited_fraction``, and the
        slopes ``dlnR_dlnV``, ``d2lnR_dlnV2`` from which the deposit profile is interpolated.
        The attributes record every scene and numerics field, the package version and the
        outcome. At each switch two samples share a time: the old state's and the new one's.

    Raises
    ------
    SimulationError
        If the run fails and ``numerics.throw`` is True; the error carries the partial
        dataset.

    Warns
    -----
    reduced.theory.CreepWarning
        If the stick friction alpha is too small to pin the line (`theory.line_creeps`);
        the ring table's ``creep`` says how far each stuck line moved.
    """
    scene = Scene() if scene is None else scene
    if not isinstance(scene, Scene):
        raise TypeError(f"scene={scene!r} must be a reduced.Scene")
    if numerics is not None and not isinstance(numerics, Numerics):
        raise TypeError(
            f"numerics={numerics!r} must be a reduced.Numerics; give single settings as keywords,"
            " simulate(scene, rtol=...)"
        )
    numerics = Numerics() if numerics is None else numerics
    if options:
        known = {f for f in Numerics.__dataclass_fields__}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown option {unknown[0]!r}; the options are the Numerics fields {sorted(known)}")
        numerics = numerics.replace(**options)
    theory.warn_if_creeping(scene)
    table, info = run_kernel(scene, numerics)
    ds = to_dataset(scene, numerics, table, info)
    if not Outcome(int(info[_layout.I_OUTCOME])).succeeded and numerics.throw:
        raise SimulationError(ds.attrs["outcome_message"], ds)
    return ds


def to_dataset(scene: Scene, numerics: Numerics, table: np.ndarray, info: np.ndarray) -> xr.Dataset:
    """Wrap a kernel result as the model's Dataset."""
    sigma = table[:, _layout.COL_SIGMA]
    volume = np.exp(-sigma)
    radius = np.exp(table[:, _layout.COL_RHO])
    angle = scene.theta_0 * volume / radius**3
    sqrt_v = np.sqrt(volume)
    t = ("t",)
    data_vars = {
        "contact_radius": (t, radius, series_attrs("contact_radius")),
        "contact_angle": (t, angle, series_attrs("contact_angle")),
        "volume": (t, volume, series_attrs("volume")),
        "height": (t, 0.5 * angle * radius, series_attrs("height")),
        "state": (t, table[:, _layout.COL_STATE].astype(np.int8), STATE_ATTRS),
        "deposited_fraction": (t, (1.0 - sqrt_v) ** 2, series_attrs("deposited_fraction")),
        "dlnR_dlnV": (
            t,
            -table[:, _layout.COL_DRHO],
            {"units": "1", "long_name": "d ln R / d ln V in the sample's state"},
        ),
        "d2lnR_dlnV2": (
            t,
            table[:, _layout.COL_D2RHO],
            {"units": "1", "long_name": "d2 ln R / d (ln V)2 in the sample's state"},
        ),
    }
    coords = {"time": (t, table[:, _layout.COL_TIME], series_attrs("time"))}
    attrs = {
        **provenance_attrs(MODEL_NAME, MODEL_TITLE, scene, RECORDED_PACKAGES),
        **numerics.as_attrs(),
        **outcome_attrs(Outcome(int(info[_layout.I_OUTCOME])), outcome_message(info, table)),
        "steps": int(info[_layout.I_STEPS]),
        "rejected_steps": int(info[_layout.I_REJECTED]),
        "switching_events": int(info[_layout.I_EVENTS]),
        "rhs_evaluations": int(info[_layout.I_RHS_EVALS]),
        "accumulation_radius": float(info[_layout.I_R_ACC]),
        "accumulation_time": float(info[_layout.I_T_ACC]),
        "drying_time": float(table[-1, _layout.COL_TIME]),
    }
    return make_dataset(data_vars, coords, attrs)


def sample_table(ds: xr.Dataset) -> np.ndarray:
    """The kernel's sample table recovered from a reduced-model Dataset."""
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be a Dataset returned by reduced.simulate, got {type(ds).__name__}")
    missing = [n for n in ("volume", "contact_radius", "dlnR_dlnV", "d2lnR_dlnV2") if n not in ds]
    if missing or ds.attrs.get("model") != MODEL_NAME:
        raise ValueError(
            f"ds has model={ds.attrs.get('model')!r} and lacks {missing}: the closed-form"
            " deposit needs a dataset returned by reduced.simulate"
        )
    var = ds.variables
    table = np.empty((ds.sizes["t"], _layout.N_COLS))
    table[:, _layout.COL_SIGMA] = -np.log(var["volume"].values)
    table[:, _layout.COL_RHO] = np.log(var["contact_radius"].values)
    table[:, _layout.COL_TIME] = var["time"].values
    table[:, _layout.COL_STATE] = var["state"].values
    table[:, _layout.COL_DRHO] = -var["dlnR_dlnV"].values
    table[:, _layout.COL_D2RHO] = var["d2lnR_dlnV2"].values
    return table


def run_summary(scene: Scene, numerics: Numerics | None = None) -> dict:
    """Rings and outcome of one run as plain numbers, without Dataset wrapping (for sweeps).

    Keys: ``outcome`` (an `Outcome`), ``outcome_message``, ``ring_count`` (visible rings, as
    in `ring_table`), ``stick_phase_count``, the arrays over stick phases (outermost first)
    ``radius_pin``, ``radius_depin``, ``solute_fraction`` and ``visible``,
    ``innermost_ring_radius`` and ``drying_time``. Failures are reported in ``outcome``,
    never raised.
    """
    table, info = run_kernel(scene, numerics)
    first, last = stick_phases(table[:, _layout.COL_STATE])
    radius_pin = np.exp(table[first, _layout.COL_RHO])
    radius_depin = np.exp(table[last, _layout.COL_RHO])
    sqrt_v = np.exp(-0.5 * table[:, _layout.COL_SIGMA])
    deposited = (1.0 - sqrt_v) ** 2
    solute = deposited[last] - deposited[first]
    visible = visible_rings(radius_pin, radius_depin, solute)
    return {
        "outcome": Outcome(int(info[_layout.I_OUTCOME])),
        "outcome_message": outcome_message(info, table),
        "ring_count": int(visible.sum()),
        "stick_phase_count": int(first.size),
        "radius_pin": radius_pin,
        "radius_depin": radius_depin,
        "solute_fraction": solute,
        "visible": visible,
        "innermost_ring_radius": innermost_ring(radius_pin, visible, float(info[_layout.I_R_ACC])),
        "drying_time": float(table[-1, _layout.COL_TIME]),
    }
