"""`simulate`: one run of the reduced model, returned as an xarray Dataset over time."""

from __future__ import annotations

import functools
import math

import numpy as np
import xarray as xr

from . import _kernel, _layout, theory
from ._layout import kernel_jit
from .contract import (
    STATE_ATTRS,
    TIME_SERIES,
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
from .contract.build import dataset_values
from .numerics import Numerics

MODEL_NAME = "reduced"
MODEL_TITLE = "Wu-Man-Doi Onsager model of a drying drop with stick-slip friction"
#: the packages whose versions a result records
RECORDED_PACKAGES = ("numpy", "numba", "xarray")

# A run takes ~0.1 ms, so what does not depend on the run is made once: the default
# settings, the variables' attributes (each Variable copies its own), and per scene and
# numerics the kernel's input vectors, whether the line creeps and the provenance attributes.
_DEFAULT_NUMERICS = Numerics()
_SERIES_ATTRS = {name: series_attrs(name) for name in TIME_SERIES}
_DRHO_ATTRS = {"units": "1", "long_name": "d ln R / d ln V in the sample's state"}
_D2RHO_ATTRS = {"units": "1", "long_name": "d2 ln R / d (ln V)2 in the sample's state"}
_T = ("t",)
#: how many scenes (and numerics) the caches keep; a sweep's points each miss them once
_CACHED_SCENES = 256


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


@functools.lru_cache(maxsize=_CACHED_SCENES)
def _prepared(scene: Scene, numerics: Numerics) -> tuple:
    """What every run of this scene with these numerics shares: kernel inputs, creeping, attributes.

    Returns the kernel's parameter and numerics vectors (callers pass copies), whether the
    line creeps (`theory.line_creeps`) and the run's attributes (callers copy them).
    """
    p, q = kernel_inputs(scene, numerics)
    attrs = {**provenance_attrs(MODEL_NAME, MODEL_TITLE, scene, RECORDED_PACKAGES), **numerics.as_attrs()}
    return p, q, theory.line_creeps(scene), attrs


#: the members of `Outcome` by code, and their attributes (`outcome_attrs`): an enum call costs 1 us
_OUTCOMES = {int(member): member for member in Outcome}
_OUTCOME_ATTRS = {int(member): outcome_attrs(member) for member in Outcome}


def _outcome(info: np.ndarray) -> Outcome:
    code = int(info[_layout.I_OUTCOME])
    return _OUTCOMES[code] if code in _OUTCOMES else Outcome(code)


def run_kernel(scene: Scene, numerics: Numerics | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The raw sample table and info vector of one run, without any Dataset wrapping.

    This is the entry point for code that runs many scenes (sweeps); see `_layout` for the
    column layout.
    """
    numerics = _DEFAULT_NUMERICS if numerics is None else numerics
    if not isinstance(scene, Scene):
        raise TypeError(f"scene={scene!r} must be a reduced.Scene")
    if not isinstance(numerics, Numerics):
        raise TypeError(f"numerics={numerics!r} must be a reduced.Numerics (or give its fields as keywords)")
    p, q, _, _ = _prepared(scene, numerics)
    return _run(scene, numerics, p, q)


def _run(scene: Scene, numerics: Numerics, p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`run_kernel` on checked arguments and their kernel inputs."""
    table, info = _kernel.integrate(p.copy(), q.copy())
    if _outcome(info).succeeded and invariant_error(scene, table) > 10.0 * numerics.rtol:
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
    rise, top = _invariant_extremes(table, math.log(scene.theta_0))
    above = math.expm1(top - math.log(scene.theta_e))
    return max(rise, above - 1e-12, 0.0)


@kernel_jit
def _invariant_extremes(table, log_theta_0):
    """max(0, largest rise of ln R) and the largest ln theta of a sample table; NaN if one is NaN."""
    rise = 0.0
    top = (log_theta_0 - table[0, _layout.COL_SIGMA]) - 3.0 * table[0, _layout.COL_RHO]
    for i in range(1, table.shape[0]):
        step = table[i, _layout.COL_RHO] - table[i - 1, _layout.COL_RHO]
        if step > rise or step != step:
            rise = step
        log_theta = (log_theta_0 - table[i, _layout.COL_SIGMA]) - 3.0 * table[i, _layout.COL_RHO]
        if log_theta > top or log_theta != log_theta:
            top = log_theta
    return rise, top


def outcome_message(info: np.ndarray, table: np.ndarray) -> str:
    """A sentence saying how a run ended, and where."""
    outcome = _outcome(info)
    last = table[-1].tolist()  # Python floats format faster than numpy's
    sigma, rho, time = last[_layout.COL_SIGMA], last[_layout.COL_RHO], last[_layout.COL_TIME]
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
    numerics = _DEFAULT_NUMERICS if numerics is None else numerics
    if options:
        known = {f for f in Numerics.__dataclass_fields__}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown option {unknown[0]!r}; the options are the Numerics fields {sorted(known)}")
        numerics = numerics.replace(**options)
    p, q, creeps, run_attrs = _prepared(scene, numerics)
    if creeps:
        theory.warn_if_creeping(scene)
    table, info = _run(scene, numerics, p, q)
    ds = _to_dataset(scene.theta_0, run_attrs, table, info)
    if numerics.throw and not _outcome(info).succeeded:
        raise SimulationError(ds.attrs["outcome_message"], ds)
    return ds


def to_dataset(scene: Scene, numerics: Numerics, table: np.ndarray, info: np.ndarray) -> xr.Dataset:
    """Wrap a kernel result as the model's Dataset."""
    return _to_dataset(scene.theta_0, _prepared(scene, numerics)[3], table, info)


def _to_dataset(theta_0: float, run_attrs: dict, table: np.ndarray, info: np.ndarray) -> xr.Dataset:
    """`to_dataset`, given the scene's theta_0 and the attributes every run of it shares (copied here)."""
    volume = np.exp(-table[:, _layout.COL_SIGMA])
    radius = np.exp(table[:, _layout.COL_RHO])
    series, state = _series(table, volume, radius, radius**3, theta_0)
    t = _T
    a = _SERIES_ATTRS
    data_vars = {
        "contact_radius": (t, radius, a["contact_radius"]),
        "contact_angle": (t, series[0], a["contact_angle"]),
        "volume": (t, volume, a["volume"]),
        "height": (t, series[1], a["height"]),
        "state": (t, state, STATE_ATTRS),
        "deposited_fraction": (t, series[2], a["deposited_fraction"]),
        "dlnR_dlnV": (t, series[3], _DRHO_ATTRS),
        "d2lnR_dlnV2": (t, series[4], _D2RHO_ATTRS),
    }
    coords = {"time": (t, table[:, _layout.COL_TIME], a["time"])}
    numbers = info.tolist()
    code = int(numbers[_layout.I_OUTCOME])
    attrs = run_attrs.copy()
    attrs.update(_OUTCOME_ATTRS[code] if code in _OUTCOME_ATTRS else outcome_attrs(Outcome(code)))
    attrs["outcome_message"] = outcome_message(info, table)
    attrs["steps"] = int(numbers[_layout.I_STEPS])
    attrs["rejected_steps"] = int(numbers[_layout.I_REJECTED])
    attrs["switching_events"] = int(numbers[_layout.I_EVENTS])
    attrs["rhs_evaluations"] = int(numbers[_layout.I_RHS_EVALS])
    attrs["accumulation_radius"] = numbers[_layout.I_R_ACC]
    attrs["accumulation_time"] = numbers[_layout.I_T_ACC]
    attrs["drying_time"] = float(table[-1, _layout.COL_TIME])
    return make_dataset(data_vars, coords, attrs)


@kernel_jit
def _series(table, volume, radius, radius_cubed, theta_0):
    """The Dataset's series that need no transcendental function, in one pass.

    Rows of the float block: theta = theta_0 V / R^3 (Eq. 2), H = theta R / 2, the deposited
    fraction (1 - sqrt V)^2, d ln R / d ln V and d2 ln R / d (ln V)2; and the states. The
    same operations, in the same order, as numpy's on whole arrays (sqrt is exact in both),
    so the same values to the bit.
    """
    n = table.shape[0]
    series = np.empty((5, n))
    state = np.empty(n, np.int8)
    for i in range(n):
        theta = theta_0 * volume[i] / radius_cubed[i]
        series[0, i] = theta
        series[1, i] = 0.5 * theta * radius[i]
        state[i] = np.int8(table[i, _layout.COL_STATE])
        rest = 1.0 - math.sqrt(volume[i])
        series[2, i] = rest * rest
        series[3, i] = -table[i, _layout.COL_DRHO]
        series[4, i] = table[i, _layout.COL_D2RHO]
    return series, state


def sample_table(ds: xr.Dataset) -> np.ndarray:
    """The kernel's sample table recovered from a reduced-model Dataset."""
    log_volume, log_radius, slope, curvature = inversion_columns(ds)
    var = ds.variables
    table = np.empty((ds.sizes["t"], _layout.N_COLS))
    table[:, _layout.COL_SIGMA] = -log_volume
    table[:, _layout.COL_RHO] = log_radius
    table[:, _layout.COL_TIME] = var["time"].values
    table[:, _layout.COL_STATE] = var["state"].values
    table[:, _layout.COL_DRHO] = -slope
    table[:, _layout.COL_D2RHO] = curvature
    return table


def inversion_columns(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ln V, ln R, dlnR/dlnV and d2lnR/dlnV2 of a reduced-model Dataset: what the deposit's inversion reads.

    ``-ln V``, ``ln R``, ``-dlnR/dlnV`` and ``d2lnR/dlnV2`` are the sample table's columns
    COL_SIGMA, COL_RHO, COL_DRHO and COL_D2RHO (`sample_table`).
    """
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be a Dataset returned by reduced.simulate, got {type(ds).__name__}")
    try:
        volume, radius, slope, curvature = dataset_values(ds, _INVERSION_INPUTS)
    except KeyError:
        volume = None
    if volume is None or ds.attrs.get("model") != MODEL_NAME:
        missing = [n for n in _INVERSION_INPUTS if n not in ds.variables]
        raise ValueError(
            f"ds has model={ds.attrs.get('model')!r} and lacks {missing}: the closed-form"
            " deposit needs a dataset returned by reduced.simulate"
        )
    return _float_array(np.log(volume)), _float_array(np.log(radius)), _float_array(slope), _float_array(curvature)


_INVERSION_INPUTS = ("volume", "contact_radius", "dlnR_dlnV", "d2lnR_dlnV2")


def _float_array(values: np.ndarray) -> np.ndarray:
    # what the simulation stores already (no copy); a file may hold another type, which
    # goes through float64 as into `sample_table`'s columns
    return values if values.dtype == np.float64 else values.astype(np.float64)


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
        "outcome": _outcome(info),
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
