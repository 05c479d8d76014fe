"""The finite-element reference of the pinned drop: its own convergence, the film against it, the cost.

Runs `comparisons.fem.refinement` (the FE in elements and in rtol), then the film at
N = 100 .. 1600 against the FE at 400 elements, rtol 1e-9 (`thinfilm_methods.film_against_fem`),
then the CPU times of the FE and of the film side by side (`fem_against_film_cost`).

    python -m comparisons.scripts.fem_reference [--cutoff 1e-3] [--quick]

A few minutes on two cores (--quick: N up to 400, the FE to 200 elements, ~1 minute).
"""

import argparse
import sys

from comparisons import fem
from comparisons.thinfilm_methods import fem_against_film_cost, film_against_fem, format_film_against_fem


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cutoff", type=float, default=1e-3, help="evaporation cut-off height (R0)")
    parser.add_argument("--quick", action="store_true", help="fewer levels")
    args = parser.parse_args(argv)
    try:
        if args.quick:
            result = fem.refinement((50, 100, 200), (1e-6, 1e-7, 1e-8), fixed_elements=100, cutoff_height=args.cutoff)
            n_cells, elements = (100, 200, 400), 200
        else:
            result = fem.refinement(cutoff_height=args.cutoff)
            n_cells, elements = (100, 200, 400, 800, 1600), 400
        print(fem.format_refinement(result), flush=True)
        print(format_film_against_fem(film_against_fem(n_cells, cutoff_height=args.cutoff, fem_elements=elements)))
        cost = fem_against_film_cost()
        print(
            "CPU s to V = 0.25 at rtol 1e-7 (least of 3, interleaved): "
            + ", ".join(f"{name} {n}: {seconds:.3f}" for (name, n), seconds in cost.items())
        )
    except ValueError as error:
        print(f"fem_reference: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
