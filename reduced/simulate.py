"""`simulate`: one run of the reduced model, returned as an xarray Dataset over time."""

from __future__ import annotations

import functools
import math

import numpy as np
import xarray as xr

from . import kernel, theory
from .contract import (
    MIN_SOLUTE,
    RESOLUTION,
    STATE_ATTRS,
    TIME_SERIES,
    Outcome,
    Scene,
    make_dataset,
    outcome_attrs,
    provenance_attrs,
    series_attrs,
)
from .contract.build import dataset_values
from .contract.rings import innermost_radius, visible_flags
from .kernel import COL_D2RHO, COL_DRHO, COL_RHO, COL_SIGMA, COL_STATE, COL_TIME, KernelRun, kernel_jit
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
    """The parameter and numerics vectors of the compiled kernel (`reduced.kernel`)."""
    return kernel.parameters(scene), kernel.numerics_vector(numerics)


@functools.lru_cache(maxsize=_CACHED_SCENES)
def _prepared(scene: Scene, numerics: Numerics) -> tuple:
    """What every run of this scene with these numerics shares: kernel inputs, creeping, attributes.

    Returns the kernel's parameter and numerics vectors (callers pass copies), whether the
    line creeps (`theory.line_creeps`) and the run's attributes (callers copy them).
    """
    p, q = kernel_inputs(scene, numerics)
    attrs = {**provenance_attrs(MODEL_NAME, MODEL_TITLE, scene, RECORDED_PACKAGES), **numerics.as_attrs()}
    return p, q, theory.line_creeps(scene), attrs


_OUTCOME_ATTRS = {int(member): outcome_attrs(member) for member in Outcome}
_SUCCEEDED = frozenset(int(member) for member in Outcome if member.succeeded)


def run_kernel(scene: Scene, numerics: Numerics | None = None) -> KernelRun:
    """One run of the compiled kernel, without any Dataset wrapping: the entry point for many runs.

    Returns a `reduced.kernel.KernelRun` (the sample table and info vector, read by name;
    it unpacks as ``table, info``).
    """
    numerics = _DEFAULT_NUMERICS if numerics is None else numerics
    if not isinstance(scene, Scene):
        raise TypeError(f"scene={scene!r} must be a reduced.Scene")
    if not isinstance(numerics, Numerics):
        raise TypeError(f"numerics={numerics!r} must be a reduced.Numerics (or give its fields as keywords)")
    p, q, _, _ = _prepared(scene, numerics)
    return _run(scene, numerics, p, q)


def _run(scene: Scene, numerics: Numerics, p: np.ndarray, q: np.ndarray) -> KernelRun:
    """`run_kernel` on checked arguments and their kernel inputs."""
    table, info = kernel.integrate_checked(p.copy(), q.copy(), math.log(scene.theta_0), math.log(scene.theta_e))
    return KernelRun(table, info)


def invariant_error(scene: Scene, table: np.ndarray) -> float:
    """How far a solution breaks the model's invariants: 0 for an exact one (`reduced.kernel.invariant_error`)."""
    return float(kernel.invariant_error(table, math.log(scene.theta_0), math.log(scene.theta_e)))


def outcome_message(info: np.ndarray, table: np.ndarray) -> str:
    """A sentence saying how a run ended, and where."""
    return KernelRun(table, info).message()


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
    if numerics.throw and ds.attrs["outcome"] not in _SUCCEEDED:
        raise SimulationError(ds.attrs["outcome_message"], ds)
    return ds


def to_dataset(scene: Scene, numerics: Numerics, table: np.ndarray, info: np.ndarray) -> xr.Dataset:
    """Wrap a kernel result as the model's Dataset."""
    return _to_dataset(scene.theta_0, _prepared(scene, numerics)[3], table, info)


def _to_dataset(theta_0: float, run_attrs: dict, table: np.ndarray, info: np.ndarray) -> xr.Dataset:
    """`to_dataset`, given the scene's theta_0 and the attributes every run of it shares (copied here)."""
    volume = np.exp(-table[:, COL_SIGMA])
    radius = np.exp(table[:, COL_RHO])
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
    coords = {"time": (t, table[:, COL_TIME], a["time"])}
    numbers = info.tolist()
    code = int(numbers[kernel.I_OUTCOME])
    attrs = run_attrs.copy()
    attrs.update(_OUTCOME_ATTRS[code] if code in _OUTCOME_ATTRS else outcome_attrs(Outcome(code)))
    last = table[-1].tolist()  # Python floats format faster than numpy's
    attrs["outcome_message"] = kernel.message_of(last, numbers)
    attrs["steps"] = int(numbers[kernel.I_STEPS])
    attrs["rejected_steps"] = int(numbers[kernel.I_REJECTED])
    attrs["switching_events"] = int(numbers[kernel.I_EVENTS])
    attrs["rhs_evaluations"] = int(numbers[kernel.I_RHS_EVALS])
    attrs["integrator"] = kernel.METHOD_NAMES[int(numbers[kernel.I_METHOD])]
    attrs["stiff_steps"] = int(numbers[kernel.I_STIFF_STEPS])
    attrs["refused_depinnings"] = int(numbers[kernel.I_REFUSED])
    attrs["rtol_used"] = numbers[kernel.I_RTOL_USED]
    attrs["tolerance_retries"] = int(numbers[kernel.I_RETRIES])
    attrs["accumulation_radius"] = numbers[kernel.I_R_ACC]
    attrs["accumulation_time"] = numbers[kernel.I_T_ACC]
    attrs["averaged_radius"] = numbers[kernel.I_R_AVG]
    attrs["averaged_time"] = numbers[kernel.I_T_AVG]
    attrs["drying_time"] = last[COL_TIME]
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
        state[i] = np.int8(table[i, COL_STATE])
        rest = 1.0 - math.sqrt(volume[i])
        series[2, i] = rest * rest
        series[3, i] = -table[i, COL_DRHO]
        series[4, i] = table[i, COL_D2RHO]
    return series, state


def sample_table(ds: xr.Dataset) -> np.ndarray:
    """The kernel's sample table recovered from a reduced-model Dataset."""
    log_volume, log_radius, slope, curvature = inversion_columns(ds)
    var = ds.variables
    table = np.empty((ds.sizes["t"], kernel.N_COLS))
    table[:, COL_SIGMA] = -log_volume
    table[:, COL_RHO] = log_radius
    table[:, COL_TIME] = var["time"].values
    table[:, COL_STATE] = var["state"].values
    table[:, COL_DRHO] = -slope
    table[:, COL_D2RHO] = curvature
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
    run = run_kernel(scene, numerics)
    table = run.table
    first, last = run.stick_phases()
    radius_pin, radius_depin, solute = kernel.ring_values(
        table[first, COL_RHO], table[last, COL_RHO], table[first, COL_SIGMA], table[last, COL_SIGMA]
    )
    flags, ring_count, innermost = visible_flags(radius_pin, radius_depin, solute, MIN_SOLUTE, RESOLUTION)
    return {
        "outcome": run.outcome,
        "outcome_message": run.message(),
        "ring_count": int(ring_count),
        "stick_phase_count": int(first.size),
        "radius_pin": radius_pin,
        "radius_depin": radius_depin,
        "solute_fraction": solute,
        "visible": flags.astype(bool),
        "innermost_ring_radius": float(innermost_radius(radius_pin, innermost, run.accumulation_radius, RESOLUTION)),
        "drying_time": run.drying_time,
    }
