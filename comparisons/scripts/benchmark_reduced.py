"""Benchmark: the reduced model against scipy's solve_ivp (LSODA, events) at equal accuracy.

Also times the compiled kernel against the kernel of a git revision (default HEAD),
interleaved on the same inputs.

    python -m comparisons.scripts.benchmark_reduced [--repeats 500] [--against REV | --against none]
"""

import argparse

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
    args = parser.parse_args(argv)
    if args.against.lower() != "none":
        print(format_kernel_comparison(compare_kernels(args.against, repeats=args.repeats)))
    print(format_benchmark(benchmark_reduced(repeats=args.repeats, method=args.method)))


if __name__ == "__main__":
    main()
