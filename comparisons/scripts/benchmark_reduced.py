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

#: the constant-angle limits (a free line on a slowly drying drop), a stiff stick-slip scene and a small alpha
STIFF_SCENES = (
    Scene(theta_r=0.0, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.2, alpha=0.0, k_ev=1e-8),
    Scene(theta_r=0.4, alpha=math.inf, k_ev=1e-8),
    Scene(theta_r=0.4, alpha=math.inf, k_ev=1e-10),
    Scene(theta_0=0.1, theta_r=0.0, alpha=0.0, k_ev=1e-10),
    Scene(k_ev=1e-8),
    # stick and slip friction nearly equal: the stiff line on its quasi-static line sticks
    Scene(theta_0=0.3, theta_e=0.66, theta_r=0.0, k_ev=1.2e-10, alpha=1.4e-3),
)
#: theta_R just below theta_e (Eq. 15 spacing 3.3e-3 R down to 3.3e-5 R): resolved below
#: 0.997 theta_e, averaged after one cycle above (`Numerics.cycle_resolution`)
FINE_CYCLE_SCENES = tuple(
    Scene(theta_r=0.4 * ratio, alpha=alpha, k_ev=1e-9)
    for ratio in (0.99, 0.995, 0.998, 0.999, 0.9999)
    for alpha in (1e6, math.inf)
)


def stiff_scene_ratios(
    repeats: int, rtol: float, scenes=STIFF_SCENES, **changes
) -> list[tuple[Scene, float, float, str]]:
    """Each scene's run time over the default scene's (the minima of interleaved runs), its time and method.

    ``changes`` are `Numerics` settings of the scenes' runs (the default scene keeps its own).
    """
    default = Numerics(rtol=rtol, throw=False)
    numerics = default.replace(**changes)
    out = []
    for scene in scenes:
        best = {"default": math.inf, "stiff": math.inf}
        for _ in range(repeats):
            for name, s, n in (("default", Scene(), default), ("stiff", scene, numerics)):
                start = time.perf_counter()
                run = run_kernel(s, n)
                best[name] = min(best[name], time.perf_counter() - start)
        how = f"{run.outcome.label}, {run.method}, {run.events} events"
        if not math.isnan(run.averaged_radius):
            how += f", averaged from R={run.averaged_radius:.3g}"
        out.append((scene, best["stiff"] / best["default"], best["stiff"], how))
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
        print("theta_R near theta_e at rtol=1e-10, time per run over the default scene's: averaged, then resolved")
        repeats = max(5, args.repeats // 100)
        averaged = stiff_scene_ratios(repeats, 1e-10, FINE_CYCLE_SCENES)
        resolved = stiff_scene_ratios(repeats, 1e-10, FINE_CYCLE_SCENES, cycle_resolution=0.0, max_events=10**6)
        for (scene, ratio, seconds, how), (_, full, _, full_how) in zip(averaged, resolved, strict=True):
            print(f"  {ratio:6.2f}  {full:8.2f}  {1e6 * seconds:8.1f} us  {how}  (resolved: {full_how})  {scene}")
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
