"""Sweeps of the reduced model over grids of scenes: the engine behind phase diagrams.

- `grid`: the axes and the points they make, validated before any run;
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
from .grid import DERIVED_AXES, SweepGrid, make_grid, resolve_derived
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
    "StoreCorruptError",
    "StoreError",
    "StoreLockedError",
    "StoreMismatchError",
    "StoreWriteError",
    "SweepGrid",
    "WorkerDiedError",
    "journal_path",
    "make_grid",
    "memory_estimate",
    "resolve_derived",
    "sweep",
]
