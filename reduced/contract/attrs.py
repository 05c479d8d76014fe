"""Attributes as netCDF stores them: scalars and strings only (no None, no bool, no dict)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np


def dataclass_attrs(obj, prefix: str) -> dict:
    """The fields of a frozen dataclass as netCDF-safe attributes (a new dict each call)."""
    return dict(_cached_attrs(obj, prefix))


@functools.lru_cache(maxsize=1024)
def _cached_attrs(obj, prefix: str) -> tuple:
    # cached: every run records its scene and numerics, and most runs share them
    pairs = []
    for field in dataclasses.fields(obj):
        if not field.repr:  # deprecated or internal fields are not part of the record
            continue
        value = getattr(obj, field.name)
        pairs.append((prefix + field.name, int(value) if isinstance(value, bool) else value))
    return tuple(pairs)


def netcdf_safe(attrs: dict) -> dict:
    """Attributes converted to what netCDF stores: None dropped, booleans as 0/1, no dicts."""
    out = {}
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        elif isinstance(value, dict):
            raise TypeError(f"attribute {key!r} is a dict, which netCDF cannot store")
        out[key] = value
    return out
