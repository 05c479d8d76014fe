"""Benchmark: the reduced model against scipy's solve_ivp (LSODA, events) and a compiled peer, at equal accuracy.

Also times the compiled kernel against the kernel of a git revision (default HEAD),
interleaved on the same inputs. The compiled peer (numbalsoda's DOP853 called from numba,
`comparisons.compiled_peer`) runs when the optional ``bench`` extra is installed: for each
contender the loosest rtol that reaches the ring accuracy (1e-6 and 1e-9), then the times.

    python -m comparisons.scripts.benchmark_reduced [--repeats 500] [--against REV | --against none] [--no-peer]
"""

import argparse
import math
import time

from comparisons import compiled_peer
from comparisons.benchmarks import benchmark_reduced, compare_kernels, format_benchmark, format_kernel_comparison
from reduced import Numerics, Scene, run_kernel

#: the constant-angle limits (a free line on a slowly drying drop) and a stiff stick-slip scene
STIFF_SCENES = (
    Scene(theta_r=0.0, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.2, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.4, alpha=math.inf, k_ev=1e-8),
    Scene(theta_r=0.4, alpha=math.inf, k_ev=1e-10),
    Scene(theta_0=0.1, theta_r=0.0, alpha=0.0, k_ev=1e-10),
    Scene(k_ev=1e-8),
)


def stiff_scene_ratios(repeats: int, rtol: float) -> list[tuple[Scene, float, float, str]]:
    """Each stiff scene's run time over the default scene's (the minima of interleaved runs), its time and method."""
    numerics = Numerics(rtol=rtol, throw=False)
    out = []
    for scene in STIFF_SCENES:
        best = {"default": math.inf, "stiff": math.inf}
        for _ in range(repeats):
            for name, s in (("default", Scene()), ("stiff", scene)):
                start = time.perf_counter()
                run = run_kernel(s, numerics)
                best[name] = min(best[name], time.perf_counter() - start)
        out.append((scene, best["stiff"] / best["default"], best["stiff"], f"{run.outcome.label}, {run.method}"))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=500, help="timed repetitions of the reduced run")
    parser.add_argument("--method", default="LSODA", help="solve_ivp method of the baseline")
    parser.add_argument(
        "--against",
        default="HEAD",
        metavar="REV",
        help="git revision whose kernel to time side by side with the working tree's ('none': skip)",
    )
    parser.add_argument("--no-peer", action="store_true", help="skip the compiled peer (numbalsoda)")
    parser.add_argument("--no-stiff", action="store_true", help="skip the stiff scenes' times against the default's")
    args = parser.parse_args(argv)
    if not args.no_stiff:
        for rtol in (1e-10, 1e-6):
            print(f"stiff scenes at rtol={rtol:g}, time per run over the default scene's (minima, interleaved):")
            for scene, ratio, seconds, how in stiff_scene_ratios(max(20, args.repeats // 10), rtol):
                print(f"  {ratio:6.2f}  {1e6 * seconds:8.1f} us  {how}  {scene}")
    if args.against.lower() != "none":
        print(format_kernel_comparison(compare_kernels(args.against, repeats=args.repeats)))
    print(format_benchmark(benchmark_reduced(repeats=args.repeats, method=args.method)))
    if args.no_peer:
        return
    if compiled_peer.available():
        print(compiled_peer.format_peer_benchmark(compiled_peer.benchmark_peer(repeats=args.repeats)))
    else:
        print(f"compiled peer skipped: {compiled_peer.unavailable_reason()}")


if __name__ == "__main__":
    main()
