"""One place that turns the caller's model, numerics and keywords into the objects of a run.

Every entry point of the thin film (`thinfilm.simulate`, `thinfilm.ring_radii`,
`thinfilm.film.ThinFilmPDE`) resolves its arguments here,
so that they accept the same keywords and refuse the same mistakes with the same words.
"""

from __future__ import annotations

import dataclasses

from reduced.contract import Scene

from .model import MODEL_FIELDS, ThinFilmModel
from .numerics import ThinFilmNumerics

#: the keywords that set a field of `ThinFilmNumerics`
NUMERICS_FIELDS = tuple(f.name for f in dataclasses.fields(ThinFilmNumerics))


def check_instance(name: str, value, cls: type, what: str) -> None:
    """Raise a ValueError naming the argument `name` unless `value` is a `cls`."""
    if not isinstance(value, cls):
        # ValueError, not TypeError: every bad argument of the project is a ValueError
        # naming it (house style), so callers catch one exception type
        raise ValueError(f"{name}={value!r} must be a {what}")  # noqa: TRY004


def check_scene(scene) -> Scene:
    """The scene of a run, or a ValueError if it is not a `reduced.contract.Scene`."""
    check_instance("scene", scene, Scene, "reduced.contract.Scene")
    return scene


def resolve(
    model: ThinFilmModel | None = None,
    numerics: ThinFilmNumerics | None = None,
    fields: dict | None = None,
    *,
    caller: str = "thinfilm.simulate",
) -> tuple[ThinFilmModel, ThinFilmNumerics]:
    """The model and numerics of a run from the caller's objects and keyword `fields`.

    A keyword sets the field of that name of either object (``n_cells=100, angle="fit"``);
    an unknown keyword is a ValueError naming it and the allowed ones.
    """
    fields = dict(fields or {})
    if model is not None:
        check_instance("model", model, ThinFilmModel, "thinfilm.ThinFilmModel")
    if numerics is None:
        numerics = ThinFilmNumerics()
    check_instance("numerics", numerics, ThinFilmNumerics, "thinfilm.ThinFilmNumerics")
    unknown = sorted(set(fields) - set(MODEL_FIELDS) - set(NUMERICS_FIELDS))
    if unknown:
        raise ValueError(
            f"{caller}() got an unknown keyword {unknown[0]!r}; the keywords are the ThinFilmModel"
            f" fields {list(MODEL_FIELDS)} and the ThinFilmNumerics fields {list(NUMERICS_FIELDS)}"
        )
    model_changes = {name: value for name, value in fields.items() if name in MODEL_FIELDS}
    numerics_changes = {name: value for name, value in fields.items() if name in NUMERICS_FIELDS}

    model = model or ThinFilmModel()
    if model_changes:
        model = model.replace(**model_changes)
    if numerics_changes:
        numerics = numerics.replace(**numerics_changes)
    return model, numerics
