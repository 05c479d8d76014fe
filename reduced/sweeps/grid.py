"""The points of a sweep: a base scene and one axis per swept field (outer product).

Every `Scene` field is an axis, and two derived ones are given relative to theta_e, which
is how the paper draws its phase diagram (Fig. 5):

``theta_r_ratio``
    theta_R / theta_e; the point's theta_r is ratio * theta_e (in [0, 1]).
``theta_0_ratio``
    theta_0 / theta_e; the point's theta_0 is ratio * theta_e (in (0, 1]).

A derived axis replaces its field: ``theta_r`` and ``theta_r_ratio`` cannot both be axes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from itertools import product

import numpy as np
from tqdm.auto import tqdm

from ..contract import Scene
from ..contract.fields import SCENE_FIELDS as SCENE_FIELD_INFO

#: derived axes: name -> (scene field, factor field); field = value * factor
DERIVED_AXES = {"theta_r_ratio": ("theta_r", "theta_e"), "theta_0_ratio": ("theta_0", "theta_e")}

SCENE_FIELDS = tuple(f.name for f in dataclasses.fields(Scene))
#: the dim of a sweep over a list of scenes
SCENE_DIM = "scene"

#: units and long names of the axes: the scene fields' (`reduced.contract.fields`) and the derived ones
AXIS_ATTRS = {
    **{name: (field.units, field.long_name) for name, field in SCENE_FIELD_INFO.items()},
    "theta_r_ratio": ("1", "receding over equilibrium angle theta_R / theta_e"),
    "theta_0_ratio": ("1", "initial over equilibrium angle theta_0 / theta_e"),
    SCENE_DIM: ("", "index of the scene in the list swept"),
}

# Fields whose allowed values depend on one another (Scene.__post_init__): points are
# validated over the product of the axes within a group, each other axis on its own.
_COUPLED = (
    {"theta_0", "theta_e", "theta_r", "theta_r_ratio", "theta_0_ratio"},
    {"alpha", "friction"},
)


@dataclasses.dataclass(frozen=True)
class SweepGrid:
    """The points of a sweep: a base scene and the values of each axis (outer product)."""

    base: Scene
    names: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    #: a sweep over a list of scenes (one axis, `SCENE_DIM`): the scenes; else None
    scenes: tuple[Scene, ...] | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.size for v in self.values)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def changes(self, index: Sequence[int]) -> dict:
        """The scene fields set at the point with multi-index `index`."""
        point = {n: _scalar(v[i]) for n, v, i in zip(self.names, self.values, index)}
        return resolve_derived(self.base, point)

    def scene(self, flat: int) -> Scene:
        """The scene at flat (C-order) index `flat`."""
        if self.scenes is not None:
            return self.scenes[flat]
        return self.base.replace(**self.changes(np.unravel_index(flat, self.shape)))


def _scalar(value):
    """A numpy scalar as a Python one (strings of an object array pass through)."""
    return value.item() if hasattr(value, "item") else value


def resolve_derived(base: Scene, point: dict) -> dict:
    """Scene-field changes for axis values that may include derived (ratio) axes."""
    changes = {n: v for n, v in point.items() if n not in DERIVED_AXES}
    theta_e = changes.get("theta_e", base.theta_e)
    for name, value in point.items():
        if name in DERIVED_AXES:
            field, _ = DERIVED_AXES[name]
            changes[field] = value * theta_e
    return changes


def _axis_values(name: str, values) -> np.ndarray:
    if name not in SCENE_FIELDS and name not in DERIVED_AXES:
        raise ValueError(
            f"unknown sweep axis {name!r}; axes are the Scene fields {', '.join(SCENE_FIELDS)}"
            f" and the derived {', '.join(DERIVED_AXES)}"
        )
    if isinstance(values, (str, bytes)) or np.ndim(values) != 1:
        raise ValueError(f"axis {name}={values!r} must be a one-dimensional sequence of values")
    if name == "friction":
        arr = np.asarray([str(v) for v in values], dtype=str)  # as netCDF reads strings back
    else:
        if any(isinstance(v, (bool, np.bool_, str)) for v in values):
            raise ValueError(f"axis {name}={values!r} must hold numbers (not booleans or strings)")
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"axis {name}={values!r} must hold numbers") from None
    if arr.size == 0:
        raise ValueError(f"axis {name!r} is empty; give at least one value")
    if len(set(arr.tolist())) != arr.size:
        raise ValueError(f"axis {name!r} repeats values; each point of a sweep must be distinct")
    if name in DERIVED_AXES:
        low_open = name == "theta_0_ratio"
        for v in arr:
            if not (v > 0.0 if low_open else v >= 0.0) or not v <= 1.0:
                bracket = "(0, 1]" if low_open else "[0, 1]"
                raise ValueError(f"axis {name} holds {v!r}, outside the allowed range {bracket}")
    return arr


def scene_list(scenes) -> SweepGrid:
    """The grid of a sweep over a list of scenes (dim `SCENE_DIM`), or a ValueError naming `scenes`."""
    if isinstance(scenes, (str, bytes, Scene)) or not hasattr(scenes, "__len__"):
        raise ValueError(f"scenes={scenes!r} must be a list of reduced.Scene")
    scenes = tuple(scenes)
    if not scenes:
        raise ValueError("scenes=[] is empty; give at least one reduced.Scene")
    for i, scene in enumerate(scenes):
        if not isinstance(scene, Scene):
            raise ValueError(f"scenes[{i}]={scene!r} must be a reduced.Scene")
    return SweepGrid(scenes[0], (SCENE_DIM,), (np.arange(len(scenes)),), scenes)


#: coupled points from which checking a grid shows a progress bar
CHECK_PROGRESS_FROM = 100_000


def make_grid(base_scene: Scene | None, axes: dict) -> SweepGrid:
    """Check the axes and every point they make; raise ValueError before any run."""
    base = Scene() if base_scene is None else base_scene
    if not isinstance(base, Scene):
        raise ValueError(f"base_scene={base!r} must be a reduced.Scene")
    if not axes:
        raise ValueError("a sweep needs at least one axis, e.g. sweep(scene, k_ev=[1e-4, 1e-3])")
    for name, (field, _) in DERIVED_AXES.items():
        if name in axes and field in axes:
            raise ValueError(f"axes {field!r} and {name!r} both set {field}; give one of them")
    names = tuple(axes)
    values = tuple(_axis_values(n, axes[n]) for n in names)
    grid = SweepGrid(base, names, values)
    # Coupled fields are checked over their product, the others one value at a time; that
    # is every point, since Scene's checks never mix fields of different groups.
    groups = [[n for n in names if n in group] for group in _COUPLED]
    groups += [[n] for n in names if not any(n in g for g in _COUPLED)]
    for group in filter(None, groups):
        columns = [values[names.index(n)] for n in group]
        count = math.prod(c.size for c in columns)
        # a long check (~5 us a point) shows a bar on a terminal
        combos = tqdm(product(*columns), total=count, desc="checking sweep points", unit="point",
                      disable=None if count > CHECK_PROGRESS_FROM else True, leave=False)  # fmt: skip
        for combo in combos:
            point = dict(zip(group, map(_scalar, combo)))
            try:
                base.replace(**resolve_derived(base, point))
            except ValueError as exc:
                where = ", ".join(f"{k}={v!r}" for k, v in point.items())
                raise ValueError(f"sweep point {where} is not a valid scene: {exc}") from None
    return grid
