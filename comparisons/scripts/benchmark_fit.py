"""Benchmark: a two-parameter ring fit with intervals (model runs counted) and the image step.

python -m comparisons.scripts.benchmark_fit [--repeats 5] [--image-pixels 2048]
"""

import argparse

from comparisons.fit_methods import benchmark_fit, format_benchmark


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed repetitions of each step")
    parser.add_argument("--image-pixels", type=int, default=2048, help="side of the synthetic image (pixels)")
    args = parser.parse_args(argv)
    print(format_benchmark(benchmark_fit(repeats=args.repeats, image_pixels=args.image_pixels)))


if __name__ == "__main__":
    main()
