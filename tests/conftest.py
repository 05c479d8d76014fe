"""Shared test settings: floating-point errors raise, figures go to a file backend, slow opt-in."""

import ast
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# The suite is a gate, so it draws the same hypothesis cases on every run and machine
# (derandomize): a red run is reproduced by running it again. `--hypothesis-profile=explore`
# draws new cases on each run, to search the domains for failures.
settings.register_profile("gate", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile("gate")


@pytest.fixture(autouse=True)
def _raise_on_floating_point_errors():
    """Overflow, invalid operations and division by zero fail the test (as in py-pde)."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


def assert_drawn(path, min_pixels=(300, 200), min_ink=0.02, min_colours=3) -> np.ndarray:
    """Check that a PNG holds a drawn figure: big enough, with ink and more than one colour.

    "Ink" is the fraction of pixels that differ from the most common (background) colour;
    an empty or blank figure has none, a figure with axes, lines and labels has several per cent.
    """
    from matplotlib.image import imread

    image = imread(Path(path))
    height, width = image.shape[:2]
    assert width >= min_pixels[0] and height >= min_pixels[1], (width, height)
    pixels = (image[..., :3].reshape(-1, 3) * 255).astype(np.uint8)
    colours, counts = np.unique(pixels, axis=0, return_counts=True)
    ink = 1.0 - counts.max() / counts.sum()
    assert ink >= min_ink, f"{path}: only {ink:.3%} of the pixels are drawn"
    assert colours.shape[0] >= min_colours, f"{path}: {colours.shape[0]} colours"
    return image


@pytest.fixture
def drawn():
    """`assert_drawn`, as a fixture."""
    return assert_drawn


#: the compiled functions most tests run, compiled by two processes side by side (`pytest_sessionstart`)
_WARM_UP = (
    "import reduced; from reduced.sweeps import _batch; ds = reduced.simulate(); reduced.ring_table(ds);"
    " reduced.deposit_profile(ds, [0.0, 0.5, 1.0]); reduced.run_summary(reduced.Scene()); _batch.warm_up()",
    "import reduced, thinfilm; thinfilm.simulate(reduced.Scene(), n_cells=16, volume_end=0.9, progress=False)",
)


def pytest_sessionstart(session):
    """Before pytest-xdist starts its workers, compile the models' numba functions once into numba's cache.

    Otherwise every worker, and every command a test starts before the cache is written,
    compiles the same kernels (about 40 s of CPU each: the reduced kernel, its sweep batch
    and the film). Two processes compile the reduced model and the film side by side; a
    failure here is left to the tests to report.
    """
    config = session.config
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", default=0):
        return
    compiling = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for code in _WARM_UP]  # fmt: skip
    for process in compiling:
        process.wait()


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="also run tests marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def imported_by():
    """A function: which of the modules `names` a fresh Python process has imported once it ran `code`."""

    def run(code: str, names: set[str]) -> list[str]:
        probe = f"{code}\nimport sys\nprint(sorted(set({sorted(names)!r}) & set(sys.modules)))"
        result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
        return ast.literal_eval(result.stdout.strip().splitlines()[-1])

    return run
