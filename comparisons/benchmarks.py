"""Side-by-side timings of the reduced model: against the solve_ivp baseline, and against its own past.

`benchmark_reduced` times the reduced model and scipy's solve_ivp in the same process on
the same scene; accuracy is the largest relative error of the ring radii against a
tight-tolerance run of the reduced kernel, which the tests check against independent
references. `compare_kernels` times the compiled kernel of the working tree against the
kernel of a git revision, interleaved on the same inputs.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import reduced
from reduced import Numerics, Scene, kernel
from reduced.simulate import kernel_inputs

from .scipy_baseline import solve_ivp_rings

REFERENCE_NUMERICS = Numerics(rtol=1e-13, atol=1e-15, max_step=0.2)


def ring_error(radius_pin: np.ndarray, reference: np.ndarray, first: int | None = None) -> float:
    """Largest relative error of the pinning radii (the first `first`, all if None); inf if the ring counts differ."""
    if radius_pin.size != reference.size:
        return float("inf")
    radius_pin, reference = radius_pin[:first], reference[:first]
    return float(np.max(np.abs(radius_pin / reference - 1.0))) if reference.size else 0.0


def median_time(func, repeats: int, warmup: int = 2) -> float:
    """Median wall time of func() in seconds, after warm-up calls."""
    for _ in range(warmup):
        func()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        samples.append(time.perf_counter() - start)
    return float(np.median(samples))


def full_run(scene: Scene, numerics: Numerics | None = None, bins: int = 1000):
    """What a user asks for: the run, its ring table and a deposit profile."""
    ds = reduced.simulate(scene, numerics)
    return ds, reduced.ring_table(ds), reduced.deposit_profile(ds, np.linspace(0.0, 1.0, bins + 1))


def benchmark_reduced(
    scene: Scene | None = None,
    target: float = 1e-6,
    repeats: int = 200,
    baseline_repeats: int = 5,
    method: str = "LSODA",
) -> dict:
    """Time the reduced model and the solve_ivp baseline at the same ring-radius accuracy.

    The baseline runs at the loosest rtol in 1e-5 ... 1e-12 whose ring radii are within
    `target` of the reference (the cheapest setting that reaches the accuracy).
    """
    scene = Scene() if scene is None else scene
    reference = reduced.run_summary(scene, REFERENCE_NUMERICS)["radius_pin"]
    ours_error = ring_error(reduced.run_summary(scene)["radius_pin"], reference)
    ours_full = median_time(lambda: full_run(scene), repeats)
    ours_kernel = median_time(lambda: reduced.run_kernel(scene), repeats)
    chosen = None
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        result = solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14)
        error = ring_error(result["radius_pin"], reference)
        if error <= target:
            chosen = (rtol, error, result["nfev"])
            break
    if chosen is None:
        raise RuntimeError(f"{method} did not reach ring-radius accuracy {target} at rtol >= 1e-12")
    rtol, base_error, nfev = chosen
    base_time = median_time(
        lambda: solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14), baseline_repeats, warmup=1
    )
    return {
        "scene": scene,
        "target_error": target,
        "reduced_error": ours_error,
        "reduced_full_run_s": ours_full,
        "reduced_kernel_s": ours_kernel,
        "baseline_method": method,
        "baseline_rtol": rtol,
        "baseline_error": base_error,
        "baseline_nfev": nfev,
        "baseline_s": base_time,
        "speedup_full_run": base_time / ours_full,
        "speedup_kernel": base_time / ours_kernel,
    }


def format_benchmark(result: dict) -> str:
    """The benchmark as a short text table."""
    return "\n".join(
        [
            f"scene: {result['scene']}",
            f"ring-radius accuracy target: {result['target_error']:.0e} (relative, against a tight run)",
            f"reduced, simulate + ring_table + 1000-bin profile: median {1e3 * result['reduced_full_run_s']:.3f} ms"
            f"  (ring error {result['reduced_error']:.1e})",
            f"reduced, kernel only:                             median {1e3 * result['reduced_kernel_s']:.3f} ms",
            f"solve_ivp {result['baseline_method']} with events, rtol={result['baseline_rtol']:.0e}:"
            f"       median {1e3 * result['baseline_s']:.2f} ms  (ring error {result['baseline_error']:.1e},"
            f" {result['baseline_nfev']} rhs calls)",
            f"speed-up: {result['speedup_full_run']:.0f}x (full run), {result['speedup_kernel']:.0f}x (kernel)",
        ]
    )


#: the compiled kernel's entry module (with `integrate`), newest layout first
KERNEL_ENTRY_MODULES = ("kernel._machine", "_kernel", "_core")


def git(*args: str, cwd: Path) -> str:
    """The output of a git command run in `cwd` (for benchmarks against earlier revisions)."""
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout


def import_package(package: str, folder: Path):
    """Import the package in `folder` under the name `package` (fresh: an earlier load is dropped)."""
    for name in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        del sys.modules[name]  # an earlier load of the same revision, from another directory
    spec = importlib.util.spec_from_file_location(
        package, folder / "__init__.py", submodule_search_locations=[str(folder)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[package] = module
    spec.loader.exec_module(module)
    return module


def _relative_imports(source: str, module: str, modules: set[str]) -> set[str]:
    """Modules (dotted, relative to the package root) that `module` imports relatively.

    ``modules`` are the package's modules at the revision (packages by their own name);
    ``from . import name`` depends on the submodule `name` if there is one, else on the
    package itself.
    """
    package = module if module in modules and f"{module}.__init__" in modules else module.rpartition(".")[0]
    needed = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import) or (isinstance(node, ast.ImportFrom) and node.level == 0):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            if any(n.split(".")[0] == "reduced" for n in names):
                raise ValueError(f"{module} imports the package absolutely; the baseline would mix revisions")
            continue
        if not isinstance(node, ast.ImportFrom):
            continue
        parts = package.split(".") if package else []
        if node.level - 1 > len(parts):
            raise ValueError(f"{module} imports from outside the package")
        base = parts[: len(parts) - (node.level - 1)]
        source_module = ".".join([*base, *([node.module] if node.module else [])])
        for alias in node.names:
            candidate = f"{source_module}.{alias.name}" if source_module else alias.name
            needed.add(candidate if candidate in modules else source_module)
    return needed - {""}


def load_kernel_at(revision: str, directory: Path):
    """Import the compiled kernel of git `revision` from `directory`, as a private package.

    The kernel's entry module at that revision (the first of `KERNEL_ENTRY_MODULES` it has)
    and every module it needs by relative imports are extracted with ``git show`` into a
    package named after the commit; packages on the way get an empty ``__init__`` unless a
    module imports from them. Returns the entry module.
    """
    root = Path(git("rev-parse", "--show-toplevel", cwd=Path(reduced.__file__).parent).strip())
    prefix = Path(reduced.__file__).parent.relative_to(root).as_posix()
    commit = git("rev-parse", "--verify", f"{revision}^{{commit}}", cwd=root).strip()
    files = git("ls-tree", "-r", "--name-only", commit, "--", prefix, cwd=root).split()
    modules = {}  # dotted name -> path in the repository
    for path in files:
        if path.endswith(".py"):
            dotted = path[len(prefix) + 1 : -3].replace("/", ".")
            modules[dotted] = path
            if dotted.endswith(".__init__"):
                modules[dotted[: -len(".__init__")]] = path
    entry = next((m for m in KERNEL_ENTRY_MODULES if m in modules), None)
    if entry is None:
        raise ValueError(f"revision {revision!r} has none of the kernel modules {KERNEL_ENTRY_MODULES} in {prefix}/")
    package = f"_baseline_kernel_{commit[:10]}"
    sources = {}
    todo = [entry]
    while todo:
        module = todo.pop()
        if module in sources:
            continue
        sources[module] = git("show", f"{commit}:{modules[module]}", cwd=root)
        todo.extend(_relative_imports(sources[module], module, set(modules)))
    target = directory / package
    for module, source in sources.items():
        path = target / modules[module][len(prefix) + 1 :]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    for init in [target, *{p.parent for p in target.rglob("*.py")}]:
        (init / "__init__.py").touch()
    import_package(package, target)
    entry_module = importlib.import_module(f"{package}.{entry}")
    layout = f"{package}.{entry.rpartition('.')[0] + '.' if '.' in entry else ''}_layout"
    entry_module.layout = importlib.import_module(layout) if importlib.util.find_spec(layout) else None
    return entry_module


def parameters_in_layout(layout, p: np.ndarray) -> np.ndarray:
    """Our parameter vector `p` rewritten in the layout of another revision's kernel (its ``_layout`` module).

    Earlier kernels took the stick weight with a flag for a pinned line (``P_ALPHA_INF``)
    and one for constant friction (``P_FRICTION``) instead of the friction law's weights of
    every state; their other entries have the same meaning under the same names.
    """
    if layout is None or getattr(layout, "N_PARAMS", None) == kernel.N_PARAMS and hasattr(layout, "P_SWITCHES"):
        return p
    ours = {name: getattr(kernel, name) for name in kernel.__all__ if name.startswith("P_")}
    old = np.zeros(layout.N_PARAMS)
    for name in dir(layout):
        if name.startswith("P_") and name in ours:
            old[getattr(layout, name)] = p[ours[name]]
    if hasattr(layout, "P_ALPHA_INF"):
        old[layout.P_ALPHA_INF] = float(p[ours["P_W_STICK"]] == 0.0)
    if hasattr(layout, "P_FRICTION"):
        old[layout.P_FRICTION] = 1.0 - p[ours["P_SWITCHES"]]
    return old


def compare_kernels(
    against: str = "HEAD", scene: Scene | None = None, numerics: Numerics | None = None, repeats: int = 500
) -> dict:
    """Median run times of the working tree's kernel and of revision `against`'s, side by side.

    Both get the ``kernel_inputs(scene, numerics)`` vectors (in the old kernel's layout:
    `parameters_in_layout`); the calls alternate (and which goes first alternates too), so
    that both see the same state of the machine. ``tables_identical`` says whether the two
    sample tables agree to the last bit.
    """
    scene = Scene() if scene is None else scene
    numerics = Numerics() if numerics is None else numerics
    p, q = kernel_inputs(scene, numerics)
    with tempfile.TemporaryDirectory(prefix="multiring-baseline-") as tmp:
        old = load_kernel_at(against, Path(tmp))
        p_old = parameters_in_layout(old.layout, p)
        start = time.perf_counter()
        old_table, _old_info = old.integrate(p_old, q)  # compiles the old kernel, in the temporary directory
        old_compile = time.perf_counter() - start
        new_table, _new_info = kernel.integrate(p, q)
        times = {"old": [], "new": []}
        inputs = {"old": p_old, "new": p}
        kernels = {"old": old.integrate, "new": kernel.integrate}
        for i in range(repeats):
            for name in ("old", "new") if i % 2 else ("new", "old"):
                start = time.perf_counter()
                kernels[name](inputs[name], q)
                times[name].append(time.perf_counter() - start)
    old_s = float(np.median(times["old"]))
    new_s = float(np.median(times["new"]))
    return {
        "scene": scene,
        "against": against,
        "against_module": old.__name__,
        "old_compile_s": old_compile,
        "old_kernel_s": old_s,
        "new_kernel_s": new_s,
        "ratio": new_s / old_s,
        "tables_identical": old_table.shape == new_table.shape and bool(np.array_equal(old_table, new_table)),
    }


def format_kernel_comparison(result: dict) -> str:
    """The kernel comparison as two short lines."""
    same = "identical" if result["tables_identical"] else "DIFFERENT"
    return "\n".join(
        [
            f"kernel of {result['against']} ({result['against_module']}), compiled in {result['old_compile_s']:.1f} s;"
            f" sample tables {same}",
            f"kernel only, old: median {1e6 * result['old_kernel_s']:.1f} us, new: median"
            f" {1e6 * result['new_kernel_s']:.1f} us, new/old = {result['ratio']:.3f}",
        ]
    )
