"""The model a sweep runs at each of its points: the reduced model by default, or any model of the contract.

A sweep runs one model over its scenes. The reduced model (the default) runs in compiled
batches (`reduced.sweeps._batch`); any other model is a `SweepModel`: a name, a run of one
scene that returns the summary a sweep stores (the keys of `reduced.run_summary`, see
`reduced.sweeps.results.SUMMARY_KEYS`), the extra numbers per scene it adds to the store
(a film's profile deviation, its steps, its run time, ...), the attributes that identify
its settings in a store, and a guess of each scene's relative cost, by which the costliest
scenes are handed out first. An extra may be a curve rather than a number: a fixed-length
array per scene over a dimension of the model's own (a time or radius sample grid fixed by
its settings, `SweepModel.samples`), held in the store over the axes and that dimension.
A plain function ``f(scene) -> dict`` is a model without extras (`as_model`).

A model is pickled to the workers (local processes or a dask cluster), so it must be an
instance of a module-level class or a module-level function.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..contract import Scene, netcdf_safe


class SweepModel:
    """A model of the result contract run by a sweep, one scene at a time.

    Subclasses set `name` and `extras` and implement `__call__`; `attrs`, `cost`,
    `batch_size` and `warm_up` have defaults.
    """

    #: the model's name, recorded with the sweep and shown by its progress bar
    name: str = "model"
    #: a title for the sweep's attrs
    title: str = "Sweep of a drying-drop model"
    #: extra float variables over the points: name -> (units, long name); NaN where a run raised
    extras: dict[str, tuple[str, str]] = {}
    #: extra curves over the points: name -> (units, long name, dim), each a fixed-length
    #: float array per scene over `dim`, whose values `samples` gives; NaN where a run raised
    curves: dict[str, tuple[str, str, str]] = {}
    #: points per task: one, for models whose runs take seconds and differ in cost
    batch_size: int = 1
    #: the packages whose versions are recorded with the sweep
    packages: tuple[str, ...] = ("numpy", "xarray")

    def __call__(self, scene: Scene) -> dict:
        """Run `scene`; return the summary keys (`reduced.sweeps.results.SUMMARY_KEYS`) and `extras`."""
        raise NotImplementedError

    def samples(self) -> dict[str, tuple[np.ndarray, dict]]:
        """The coordinate of each dim of `curves`: dim -> (values, attrs); part of a store's identity."""
        return {}

    def attrs(self) -> dict:
        """The settings of the model that a store's identity includes (netCDF-safe)."""
        return {}

    def cost(self, scene: Scene) -> float:
        """A guess of the relative cost of `scene`: the costliest scenes are handed out first."""
        return 1.0

    def warm_up(self) -> None:
        """Compile or load what the runs need, once in the parent before local workers are forked."""


class FunctionModel(SweepModel):
    """A module-level function ``f(scene) -> dict`` of the summary keys, as a model without extras."""

    def __init__(self, function: Callable):
        self.function = function
        self.name = f"{function.__module__}.{function.__qualname__}"

    def __call__(self, scene: Scene) -> dict:
        return self.function(scene)


def as_model(model) -> SweepModel:
    """`model` as a `SweepModel` (a function is wrapped), or a TypeError naming it."""
    if isinstance(model, SweepModel):
        return model
    if callable(model) and not isinstance(model, type):
        return FunctionModel(model)
    raise TypeError(f"model={model!r} must be a reduced.sweeps.SweepModel or a function scene -> summary dict")


def model_attrs(model: SweepModel) -> dict:
    """The attrs a store records for `model`: its name, class and settings."""
    kind = type(model)
    return netcdf_safe({"sweep_model": model.name, "sweep_model_class": f"{kind.__module__}.{kind.__qualname__}",
                        **model.attrs()})  # fmt: skip


def extra_vars(model: SweepModel | None) -> dict[str, tuple[str, str, tuple, tuple]]:
    """The extra variables of `model` over the points: name -> (units, long name, extra dims, extra shape).

    A scalar extra has no extra dims; a curve has its dim, of the length of its coordinate
    in `SweepModel.samples`. A ValueError names a curve whose dim has no coordinate.
    """
    if model is None:
        return {}
    out = {name: (units, long_name, (), ()) for name, (units, long_name) in model.extras.items()}
    samples = model.samples() if model.curves else {}
    for name, (units, long_name, dim) in model.curves.items():
        if dim not in samples:
            raise ValueError(f"model={model.name}: curve {name!r} is over dim {dim!r}, which samples() does not give")
        out[name] = (units, long_name, (dim,), (len(samples[dim][0]),))
    return out
