"""The README's Python examples run as written (each block in a fresh process)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.DOTALL)


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True)


def _slow(block: str) -> bool:
    # a sweep, a fit, a liquid by name (CoolProp's import alone takes 2-3 s)
    return "sweep(" in block or "fit_rings(" in block or "liquid=" in block


def test_the_readme_has_python_examples():
    assert len(BLOCKS) >= 2
    assert any("reduced.simulate" in block for block in BLOCKS)


@pytest.mark.parametrize(
    "index",
    # a sweep, the photograph's fit (about 15 s) and the water drop in the slow tier
    [pytest.param(i, marks=pytest.mark.slow) if _slow(block) else i for i, block in enumerate(BLOCKS)],
)
def test_readme_example_runs(index, tmp_path):
    result = _run(BLOCKS[index], tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Traceback" not in result.stderr


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.DOTALL)
    tests = [c for c in commands if "pytest" in c]
    assert len(tests) == 1
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests[0] in ci  # verbatim, as one line of the CI script
