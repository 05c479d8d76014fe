"""A sweep's results on disk: one netCDF file, filled through a journal of atomic parts.

For ``store="map.nc"`` the finished points go to ``map.nc.parts/`` as they arrive
(`reduced.sweeps.journal`: the layout), and ``map.nc`` is written once every point is done
(`reduced.sweeps.streamed`), after which the journal is removed. A finished store asked for
again is checked and returned open (`reduced.sweeps.finished`).

Why netCDF parts rather than one growing file. HDF5 (under netCDF-4) keeps metadata in a
cache that a process killed in the middle of a write can leave inconsistent, losing the
whole file; so no file here is ever modified. Each part is written under a temporary name,
flushed to disk and renamed into place (`reduced.sweeps.files`), and the final file is made
the same way. A crash therefore loses at most the results not yet flushed, never ones
already saved, and a restarted sweep reads the parts to learn which points are done.
zarr would give the same property chunk by chunk, but it is not a dependency of the
package, and a sweep's results fit a single netCDF file that every tool reads.

Integrity. Every file carries the SHA-256 of its data (``multiring_sha256``: every
variable's name, type, shape and values; `reduced.sweeps.checksum`), checked whenever it is
read: a part that fails the check, or cannot be read at all, is named in a warning, moved to
``<store>.parts/damaged/`` and its points run again; a damaged finished store is refused
with `StoreCorruptError`. A write that fails (a full disk, a read-only folder) removes its
temporary file and raises `StoreWriteError` naming the file and the cause: the parts saved
before stay, and the same sweep resumes once the cause is gone. If a part of many batches
does not fit, the batches are saved a part each until one does not, so that a nearly full
disk keeps what it can. HDF5 itself never sees the failed write (`reduced.sweeps.files`):
it cannot recover from one and would crash the process. A second process sweeping
into the same store gets `StoreLockedError`. All three are `StoreError`s.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from .checksum import CHECKSUM_ATTR, data_checksum, file_checksum
from .errors import StoreCorruptError, StoreError, StoreLockedError, StoreMismatchError, StoreWriteError
from .files import read_verified
from .finished import open_finished, open_streamed
from .journal import ENTRY_COUNT, PART_ENTRY, PART_POINT, Journal, journal_path, padded
from .streamed import write_streamed

__all__ = [
    "CHECKSUM_ATTR",
    "ENTRY_COUNT",
    "PART_ENTRY",
    "PART_POINT",
    "StoreCorruptError",
    "StoreError",
    "StoreLockedError",
    "StoreMismatchError",
    "StoreWriteError",
    "SweepStore",
    "data_checksum",
    "file_checksum",
    "journal_path",
    "padded",
    "read_verified",
    "usable_cores",
]


def usable_cores() -> int:
    """The number of cores this process may use: a sweep's default workers, the final write's threads."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


class SweepStore:
    """The on-disk store of one sweep: its journal while it runs, then its final file.

    Parameters
    ----------
    path : str or Path
        The final netCDF file.
    grid : xarray.Dataset
        The sweep's identity: its axes as coordinates and its settings as attrs. A store
        already on disk must hold the same, else `StoreMismatchError` is raised.
    """

    def __init__(self, path, grid: xr.Dataset):
        self.path = Path(path)
        self.grid = grid
        self.journal = Journal(self.path)

    @property
    def ring_width(self) -> int:
        """The widest ring dimension of the parts saved so far."""
        return self.journal.ring_width

    def complete(self) -> xr.Dataset | None:
        """The finished sweep, if the final file exists and matches; else None."""
        self._check_path()
        return open_finished(self.path, self.grid)

    def open(self) -> np.ndarray:
        """Create or reopen the journal, lock it, and return the flat indices of the points already saved."""
        self._check_path()
        if not self.path.parent.is_dir():
            raise ValueError(f"store={str(self.path)!r}: the folder {str(self.path.parent)!r} does not exist")
        return self.journal.open(self.grid)

    def append(self, part: xr.Dataset) -> None:
        """Save the results of some points as a new part of the journal."""
        self.journal.append(part)

    def finish_streamed(
        self, template: xr.Dataset, point_dims: tuple, encoding: dict, progress: bool | None = None
    ) -> xr.Dataset:
        """Write the final file from the parts, one at a time, and remove the journal; return it opened.

        `template` describes the final Dataset: its coordinates, attrs and data variables
        (dims, dtype, attrs; their values are not read). Every point's values come from
        the parts, and the final file holds exactly what the Dataset over all parts would
        (`tests/reduced/test_store.py` checks it), without all of them in memory at once.
        """
        trusted = frozenset(self.journal.verified)
        try:
            # the workers are done: the ring tables are compressed on every core
            widths = write_streamed(
                template, self.journal.parts(), self.path, point_dims, encoding, progress, trusted, usable_cores()
            )
        except StoreWriteError as exc:
            self.close()
            raise StoreWriteError(
                f"{exc}; every point is kept in {self.journal.directory}: run the same sweep again once the"
                " cause is gone"
            ) from None
        except BaseException:
            self.close()
            raise
        self.remove_journal()
        return open_streamed(self.path, widths)

    def remove_journal(self) -> None:
        """Release the lock and remove the journal (damaged parts set aside stay)."""
        self.journal.remove()

    def close(self) -> None:
        """Release the journal's lock."""
        self.journal.close()

    def _check_path(self) -> None:
        if self.path.is_dir():
            raise ValueError(f"store={str(self.path)!r} is a directory; give the path of a .nc file")
