"""Benchmark: the reduced model against scipy's solve_ivp (LSODA, events) and a compiled peer, at equal accuracy.

Also times the compiled kernel against the kernel of a git revision (default HEAD),
interleaved on the same inputs. The compiled peer (numbalsoda's DOP853 called from numba,
`comparisons.compiled_peer`) runs when the optional ``bench`` extra is installed: for each
contender the loosest rtol that reaches the ring accuracy (1e-6 and 1e-9), then the times.

    python -m comparisons.scripts.benchmark_reduced [--repeats 500] [--against REV | --against none] [--no-peer]
"""

import argparse

from comparisons import compiled_peer
from comparisons.benchmarks import benchmark_reduced, compare_kernels, format_benchmark, format_kernel_comparison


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
    args = parser.parse_args(argv)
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
