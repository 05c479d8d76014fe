"""Why a sweep's store cannot be used as it is: the errors the store raises."""


class StoreMismatchError(ValueError):
    """A store on disk holds a different sweep from the one asked for."""


class StoreError(RuntimeError):
    """A store that cannot be used as it is: damaged, not writable, or in use."""


class StoreCorruptError(StoreError):
    """A file of the store fails its checksum or cannot be read."""


class StoreWriteError(StoreError):
    """A file of the store could not be written (full disk, read-only folder, ...)."""


class StoreLockedError(StoreError):
    """Another process is sweeping into the same store."""
