"""The README's table of photographs: `rings_from_image` on each effect of a real photograph, scored.

    python -m comparisons.scripts.photograph_table [--seed N]

Each row is `comparisons.fit_methods.photograph_check` of one of `PHOTO_EFFECTS` (a seeded
synthetic photograph of the Fig. 2 drop with a pinned line, 640 x 640 pixels, R0 = 250
pixels, blur 1.5 px, noise 0.02 unless the effect says otherwise); the table is printed as
Markdown.
"""

from __future__ import annotations

import argparse
import tempfile

from comparisons import fit_methods


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1, help="seed of the noise and the dust (default: %(default)s)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        rows = fit_methods.photograph_table(folder, seed=args.seed)
    print(fit_methods.format_photograph_table(rows))
    return 0 if all(row["goals_met"] for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
