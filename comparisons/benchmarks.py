"""Side-by-side timing of the reduced model against the solve_ivp baseline.

Both are timed in the same process on the same scene; accuracy is the largest relative
error of the ring radii against a tight-tolerance run of the reduced kernel, which the
tests check against independent references.
"""

from __future__ import annotations

import time

import numpy as np

import reduced
from reduced import Numerics, Scene

from .scipy_baseline import solve_ivp_rings

REFERENCE_NUMERICS = Numerics(rtol=1e-13, atol=1e-15, max_step=0.2)


def ring_error(radius_pin: np.ndarray, reference: np.ndarray) -> float:
    """Largest relative error of the pinning radii; inf if the ring counts differ."""
    if radius_pin.size != reference.size:
        return float("inf")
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


def benchmark_reduced(scene: Scene | None = None, target: float = 1e-6, repeats: int = 200,
                      baseline_repeats: int = 5, method: str = "LSODA") -> dict:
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
    base_time = median_time(lambda: solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14),
                            baseline_repeats, warmup=1)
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
