"""Benchmark: the thin film against the thin film of an earlier git revision, side by side.

Times `thinfilm.simulate` and the revision's (default b9de486, the previous release) on the
pinned drop and the default (the paper's Fig. 2) stick-slip scene at two tolerances,
interleaved in one process, with each version's ring error against a fine run of the
working tree, and the working tree's run to its own end of drying.

    python -m comparisons.scripts.benchmark_thinfilm [--repeats 5] [--against REV] [--n-cells 200]
    python -m comparisons.scripts.benchmark_thinfilm --methods [--repeats 3]

With --methods it compares the working tree's Rosenbrock methods (ROS2, ROS34PW2) on the
Fig. 2 scene instead, in CPU seconds.
"""

import argparse

from comparisons.thinfilm_methods import (
    PREVIOUS_RELEASE,
    benchmark_against_revision,
    benchmark_methods,
    format_method_benchmark,
    format_revision_benchmark,
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--against", default=PREVIOUS_RELEASE, metavar="REV", help="git revision of the baseline")
    parser.add_argument("--n-cells", type=int, default=200, help="cells of both runs")
    parser.add_argument("--methods", action="store_true", help="compare the Rosenbrock methods instead")
    args = parser.parse_args(argv)
    if args.methods:
        print(format_method_benchmark(benchmark_methods(args.repeats, args.n_cells)))
        return
    print(format_revision_benchmark(benchmark_against_revision(args.against, args.repeats, args.n_cells)))


if __name__ == "__main__":
    main()
