"""Benchmark: the reduced model against scipy's solve_ivp (LSODA, events) at equal accuracy.

    python -m comparisons.scripts.benchmark_reduced [--repeats 500]
"""

import argparse

from comparisons.benchmarks import benchmark_reduced, format_benchmark


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=500, help="timed repetitions of the reduced run")
    parser.add_argument("--method", default="LSODA", help="solve_ivp method of the baseline")
    args = parser.parse_args(argv)
    print(format_benchmark(benchmark_reduced(repeats=args.repeats, method=args.method)))


if __name__ == "__main__":
    main()
