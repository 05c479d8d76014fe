"""Sweeps of a model (the reduced one by default) over grids of scenes: phase diagrams, model comparisons.

- `grid`: the axes and the points they make (or a list of scenes), validated before any run;
- `model`: the model run at each point: the reduced one by default, or any `SweepModel`;
- `results`: one batch of points run in a worker, and the assembly over the grid;
- `_batch`: a batch of points run and summarised in compiled code, by the model's own
  compiled functions;
- `executors`: this process, local worker processes, or a dask cluster;
- `store`: the resumable on-disk store, `SweepStore`, made of
  - `journal`: the journal of atomic netCDF parts holding the points finished so far,
  - `streamed`: the final file, written from the parts without holding the results whole,
  - `finished`: a finished store opened for reading,
  - `files` and `checksum`: each file written atomically with the SHA-256 of its data, checked when read,
  - `errors`: why a store cannot be used;
- `driver`: `sweep`, the entry point, with progress and saving.
"""

from .driver import memory_estimate, sweep
from .executors import WorkerDiedError
from .grid import DERIVED_AXES, SweepGrid, make_grid, resolve_derived, scene_list
from .model import FunctionModel, SweepModel, as_model
from .store import (
    StoreCorruptError,
    StoreError,
    StoreLockedError,
    StoreMismatchError,
    StoreWriteError,
    journal_path,
)

__all__ = [
    "DERIVED_AXES",
    "FunctionModel",
    "StoreCorruptError",
    "StoreError",
    "StoreLockedError",
    "StoreMismatchError",
    "StoreWriteError",
    "SweepGrid",
    "SweepModel",
    "WorkerDiedError",
    "as_model",
    "journal_path",
    "make_grid",
    "memory_estimate",
    "resolve_derived",
    "scene_list",
    "sweep",
]
