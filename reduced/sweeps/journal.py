"""The journal of a sweep: the directory of atomic parts that holds the points finished so far.

Layout, for ``store="map.nc"``::

    map.nc.parts/grid.nc          the sweep's identity: axes as coordinates, every setting as attrs
    map.nc.parts/part-000001.nc   results of some points (their flat indices in ``point``; their
                                  ring tables flat over ``entry``, ``ring_entries`` a point)
    map.nc.parts/part-000002.nc   ...
    map.nc.parts/lock             held by the process sweeping into the store
    map.nc.parts/damaged/         parts that failed their checksum, kept for inspection

No file here is ever modified: each is written once, atomically (`reduced.sweeps.files`),
so a crash loses at most the results not yet saved, and a restarted sweep reads the parts
to learn which points are done.
"""

from __future__ import annotations

import contextlib
import os
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from .checksum import CHECKSUM_ATTR
from .errors import StoreCorruptError, StoreLockedError, StoreMismatchError, StoreWriteError
from .files import read_verified, write_atomic

#: file descriptors of the journal locks this process holds: a forked worker closes its
#: copies (`executors`), so that the lock ends with the process that took it, not with the
#: last of its workers (a resumed sweep found the store locked by workers still dying)
HELD_LOCKS: set[int] = set()

GRID_FILE = "grid.nc"
PART_PREFIX = "part-"
DAMAGED = "damaged"
#: a part's dims: its points, and the entries of their ring tables one point after another
PART_POINT, PART_ENTRY = "point", "entry"
#: the variable of a part that says how many ring-table entries each point has
ENTRY_COUNT = "ring_entries"


def journal_path(path) -> Path:
    """The directory holding a sweep's parts while it runs."""
    return Path(str(path) + ".parts")


def padded(values: np.ndarray, counts: np.ndarray, width: int) -> np.ndarray:
    """Flat ring-table entries (`counts` per point, point after point) as a (points, width) table, NaN-padded."""
    out = np.full((counts.size, width), np.nan)
    if values.size:
        starts = np.cumsum(counts) - counts
        rows = np.repeat(np.arange(counts.size), counts)
        out[rows, np.arange(values.size) - np.repeat(starts, counts)] = values
    return out


def identity_differences(expected: xr.Dataset, found: xr.Dataset) -> list[str]:
    """What differs between two sweeps' identities (axes, their values and all settings)."""
    out = []
    for name in expected.coords:
        if name not in found.coords:
            out.append(f"no axis {name!r}")
            continue
        a, b = expected[name].values, found[name].values
        if a.shape != b.shape or not np.array_equal(a, b):
            out.append(f"other values of axis {name!r}")
    for key in sorted((set(expected.attrs) | set(found.attrs)) - {CHECKSUM_ATTR}):
        a, b = expected.attrs.get(key), found.attrs.get(key)
        same = np.array_equal(a, b) if a is not None and b is not None else a is b
        if not same:
            out.append(f"{key}={b!r} instead of {a!r}")
    return out


def check_identity(expected: xr.Dataset, found: xr.Dataset, where: Path) -> None:
    """`StoreMismatchError` unless the file at `where` holds the sweep of identity `expected`."""
    differences = identity_differences(expected, found)
    if differences:
        raise StoreMismatchError(
            f"the store {str(where)!r} holds a different sweep ({'; '.join(differences[:4])});"
            " remove it or choose another store"
        )


class Journal:
    """The parts of the sweep into `store`, in ``<store>.parts/``; one process at a time (a lock)."""

    def __init__(self, store: Path):
        self.store = store
        self.directory = journal_path(store)
        self._lock_file = None
        self._next_part = 1
        #: the parts this process wrote or checked: the final write reads them unchecked
        self.verified: set[Path] = set()
        #: the widest ring dimension of the parts saved so far
        self.ring_width = 0
        #: the points saved in the journal's parts
        self.saved_count = 0

    def open(self, grid: xr.Dataset) -> np.ndarray:
        """Create or reopen the journal of sweep `grid`, lock it; return the flat indices of the points saved."""
        try:
            self.directory.mkdir(exist_ok=True)
        except OSError as exc:
            raise StoreWriteError(f"cannot create {self.directory}: {exc.strerror or exc}") from None
        self._lock()
        try:
            self._check_grid(grid)
            for stale in self.directory.glob("*.tmp"):  # a write cut short: its points are not done
                stale.unlink()
            return self._saved_points()
        except BaseException:
            self.close()  # a grid that cannot be written (a full disk) leaves no lock behind
            raise

    def parts(self) -> list[Path]:
        """The parts in the journal, oldest first."""
        return sorted(self.directory.glob(PART_PREFIX + "*.nc"))

    def append(self, part: xr.Dataset) -> None:
        """Save the results of some points as a new part."""
        path = self.directory / f"{PART_PREFIX}{self._next_part:06d}.nc"
        try:
            write_atomic(part, path)
        except StoreWriteError as exc:
            raise StoreWriteError(
                f"{exc}; the {self.saved_count} points saved before are kept in {self.directory}: run the"
                " same sweep again once the cause is gone"
            ) from None
        self._next_part += 1
        self.verified.add(path)
        self.saved_count += part.sizes[PART_POINT]
        self.ring_width = max(self.ring_width, int(part[ENTRY_COUNT].values.max(initial=0)))

    def remove(self) -> None:
        """Release the lock and remove the journal (damaged parts set aside stay)."""
        self.close()
        for item in self.directory.iterdir():
            if item.is_file():
                item.unlink()
        with contextlib.suppress(OSError):
            self.directory.rmdir()

    def close(self) -> None:
        """Release the journal's lock."""
        if self._lock_file is not None:
            HELD_LOCKS.discard(self._lock_file.fileno())
            self._lock_file.close()
            self._lock_file = None

    def _check_grid(self, grid: xr.Dataset) -> None:
        """Refuse a journal of another sweep; set a damaged grid file aside; write the grid file if absent."""
        grid_path = self.directory / GRID_FILE
        if grid_path.exists():
            try:
                found = read_verified(grid_path)
            except StoreCorruptError as exc:
                self._set_aside(grid_path, exc)
            else:
                check_identity(grid, found, self.directory)
        if not grid_path.exists():
            write_atomic(grid, grid_path)

    def _saved_points(self) -> np.ndarray:
        """The points of every part that passes its checksum; the others are set aside."""
        saved = []
        for part_path in self.parts():
            self._next_part = max(self._next_part, int(part_path.stem[len(PART_PREFIX) :]) + 1)
            try:
                part = read_verified(part_path)
                if ENTRY_COUNT not in part:
                    raise StoreCorruptError(f"{part_path} has no variable {ENTRY_COUNT!r}")
            except StoreCorruptError as exc:
                self._set_aside(part_path, exc)
                continue
            self.verified.add(part_path)
            saved.append(part[PART_POINT].values)
            self.ring_width = max(self.ring_width, int(part[ENTRY_COUNT].values.max(initial=0)))
        saved = np.concatenate(saved) if saved else np.empty(0, np.int64)
        self.saved_count = saved.size
        return saved

    def _set_aside(self, path: Path, reason: Exception) -> None:
        """Move a damaged file out of the journal (kept for inspection) and say so."""
        damaged = self.directory / DAMAGED
        damaged.mkdir(exist_ok=True)
        target = damaged / path.name
        os.replace(path, target)
        # stacklevel: the caller of `reduced.sweep` (through SweepStore.open and Journal.open)
        warnings.warn(f"{reason}; moved to {target}, its points will be run again", RuntimeWarning, stacklevel=6)

    def _lock(self) -> None:
        # Two sweeps appending to one journal would interleave parts of different runs; an
        # advisory lock (released by the OS if the process dies) keeps a second one out.
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX
            return
        handle = open(self.directory / "lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            raise StoreLockedError(f"another process is running a sweep into {str(self.store)!r}") from None
        self._lock_file = handle
        HELD_LOCKS.add(handle.fileno())
