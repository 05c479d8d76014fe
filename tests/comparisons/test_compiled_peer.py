"""The compiled peer of the benchmarks (numbalsoda's DOP853 on the kernel's equations and state machine)."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from comparisons import compiled_peer
from reduced import Numerics, Scene, run_summary

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(not compiled_peer.available(), reason=compiled_peer.unavailable_reason() or "available")
def test_the_compiled_peer_finds_the_kernels_rings():
    # numbalsoda's DOP853 on the same equations, switches located by hand: the same rings as
    # the kernel's tight run (measured: 1.6e-9 at rtol 1e-10 on the default scene)
    scene = Scene()
    reference = run_summary(scene, Numerics(rtol=1e-13, atol=1e-15))["radius_pin"]
    with compiled_peer.quiet_solver():
        result = compiled_peer.peer_rings(scene, rtol=1e-10)
    assert result["ok"] and result["events"] == 15
    assert result["radius_pin"].size == reference.size == 8
    np.testing.assert_allclose(result["radius_pin"], reference, rtol=1e-8)
    # loose tolerances move the rings: the comparison measures something
    with compiled_peer.quiet_solver():
        loose = compiled_peer.peer_rings(scene, rtol=1e-5)
    assert np.max(np.abs(loose["radius_pin"] / reference - 1.0)) > 1e-8


def test_the_compiled_peer_module_imports_without_numbalsoda():
    # CI does not install the 'bench' extra: the module imports and says why the peer cannot run
    script = textwrap.dedent(
        """
        import sys
        sys.modules["numbalsoda"] = None  # as if not installed: its import raises ImportError
        from comparisons import compiled_peer
        from reduced import Scene
        assert not compiled_peer.available()
        print(compiled_peer.unavailable_reason())
        try:
            compiled_peer.peer_rings(Scene())
        except RuntimeError as error:
            print("refused:", error)
        """
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "numbalsoda is not installed" in result.stdout and "gfortran and cmake" in result.stdout
    assert "refused: numbalsoda is not installed" in result.stdout
