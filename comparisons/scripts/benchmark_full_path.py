"""Benchmark: what a user asks of the reduced model (a run, its ring table, a deposit profile), step by step.

Times, interleaved in one process on the default scene, the compiled kernel alone
(`reduced.run_kernel`), `simulate`, `ring_table`, a `deposit_profile` of `--bins` annuli and
the full path (all three), each as the median over `--repeats` rounds after a warm-up, and
reports each against the kernel of the same package. With ``--against REV`` the package of
that git revision is imported side by side (from a private copy, with its own compiled
cache) and timed in the same rounds, so the two see the same machine.

    python -m comparisons.scripts.benchmark_full_path [--repeats 2000] [--against HEAD | --against none]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

import reduced
from comparisons.benchmarks import git, import_package

#: the full path's target on the default scene, in seconds
TARGET_S = 0.2e-3
STEPS = ("kernel", "simulate", "ring_table", "deposit_profile", "full path")


def load_reduced_at(revision: str, directory: Path):
    """Import the whole `reduced` package of git `revision` from `directory`, as a private package.

    The files are written only where missing, so a `directory` kept between runs keeps the
    compiled cache of that revision's kernel.
    """
    root = Path(git("rev-parse", "--show-toplevel", cwd=Path(reduced.__file__).parent).strip())
    prefix = Path(reduced.__file__).parent.relative_to(root).as_posix()
    commit = git("rev-parse", "--verify", f"{revision}^{{commit}}", cwd=root).strip()
    target = directory / f"_baseline_reduced_{commit[:10]}"
    for path in git("ls-tree", "-r", "--name-only", commit, "--", prefix, cwd=root).split():
        if path.endswith(".py"):
            destination = target / path[len(prefix) + 1 :]
            if not destination.exists():
                destination.parent.mkdir(parents=True, exist_ok=True)
                destination.write_text(git("show", f"{commit}:{path}", cwd=root))
    return import_package(target.name, target)


def steps(package, bins: int) -> dict:
    """The timed steps of one package, on its default scene."""
    scene = package.Scene()
    edges = np.linspace(0.0, 1.0, bins + 1)
    ds = package.simulate(scene)

    def full():
        run = package.simulate(scene)
        return package.ring_table(run), package.deposit_profile(run, edges)

    return {
        "kernel": lambda: package.run_kernel(scene),
        "simulate": lambda: package.simulate(scene),
        "ring_table": lambda: package.ring_table(ds),
        "deposit_profile": lambda: package.deposit_profile(ds, edges),
        "full path": full,
    }


def time_interleaved(contenders: dict, repeats: int, warmup: int = 50) -> dict:
    """Median wall time (s) of every contender; each round runs all of them, in a rotating order."""
    names = list(contenders)
    for _ in range(warmup):
        for name in names:
            contenders[name]()
    samples = {name: [] for name in names}
    clock = time.perf_counter
    for i in range(repeats):
        shift = i % len(names)
        for name in names[shift:] + names[:shift]:
            func = contenders[name]
            start = clock()
            func()
            samples[name].append(clock() - start)
    return {name: float(np.median(values)) for name, values in samples.items()}


def same_results(new, old, bins: int) -> str:
    """Whether the two packages give the same run, ring table and profile on the default scene."""
    edges = np.linspace(0.0, 1.0, bins + 1)
    ds_new, ds_old = new.simulate(new.Scene()), old.simulate(old.Scene())
    notes = []
    for name, a, b in (("run", ds_new, ds_old), ("ring table", new.ring_table(ds_new), old.ring_table(ds_old))):
        keys = set(a.attrs) ^ set(b.attrs)
        differing = sorted(k for k in set(a.attrs) & set(b.attrs) if str(a.attrs[k]) != str(b.attrs[k]))
        same_vars = a.drop_attrs().identical(b.drop_attrs())
        attrs = ", ".join(sorted(keys | set(differing))) or "none"
        notes.append(f"{name}: variables {'identical' if same_vars else 'DIFFERENT'}, attrs differing: {attrs}")
    mu_new, mu_old = new.deposit_profile(ds_new, edges), old.deposit_profile(ds_old, edges)
    scale = float(np.max(np.abs(mu_old.values)))
    difference = float(np.max(np.abs(mu_new.values - mu_old.values))) / scale
    same_coords = xr.Dataset(coords=mu_new.coords).identical(xr.Dataset(coords=mu_old.coords))
    coords = "identical" if same_coords else "DIFFERENT"
    notes.append(f"profile: largest difference {difference:.1e} of the largest density, coordinates {coords}")
    return "\n".join(notes)


def report(times: dict, label: str) -> list[str]:
    """Lines for one package: each step's median and its ratio to the kernel."""
    kernel = times["kernel"]
    lines = [f"{label}:"]
    for name in STEPS:
        lines.append(f"  {name:16s} {1e6 * times[name]:8.1f} us   {times[name] / kernel:5.2f} x kernel")
    overhead = times["full path"] - kernel
    verdict = "meets" if times["full path"] <= TARGET_S else "misses"
    lines.append(
        f"  full path minus kernel {1e6 * overhead:.1f} us; full path {verdict} the {1e3 * TARGET_S:.1f} ms target"
    )
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000, help="timed rounds (each runs every step once)")
    parser.add_argument("--bins", type=int, default=1000, help="annuli of the deposit profile")
    parser.add_argument(
        "--against",
        default="HEAD",
        metavar="REV",
        help="git revision whose package to time side by side with the working tree's ('none': skip)",
    )
    parser.add_argument(
        "--baseline-dir",
        type=Path,
        default=None,
        help="where to keep the revision's copy and its compiled cache (default: a temporary directory)",
    )
    args = parser.parse_args(argv)
    contenders = {f"new {name}": func for name, func in steps(reduced, args.bins).items()}
    with tempfile.TemporaryDirectory(prefix="multiring-baseline-") as tmp:
        old = None
        if args.against.lower() != "none":
            start = time.perf_counter()
            old = load_reduced_at(args.against, args.baseline_dir or Path(tmp))
            old_steps = steps(old, args.bins)  # compiles the revision's kernel unless cached
            print(f"{args.against}: imported (and compiled) in {time.perf_counter() - start:.1f} s")
            contenders.update({f"old {name}": func for name, func in old_steps.items()})
        times = time_interleaved(contenders, args.repeats)
    new_times = {name: times[f"new {name}"] for name in STEPS}
    lines = [f"default scene, {args.bins}-bin profile, medians of {args.repeats} interleaved rounds"]
    lines += report(new_times, "working tree")
    if old is not None:
        old_times = {name: times[f"old {name}"] for name in STEPS}
        lines += report(old_times, args.against)
        lines.append(f"working tree / {args.against}:")
        for name in STEPS:
            lines.append(f"  {name:16s} {new_times[name] / old_times[name]:5.2f}")
        overhead_ratio = (new_times["full path"] - new_times["kernel"]) / (old_times["full path"] - old_times["kernel"])
        lines.append(f"  {'full minus kernel':16s} {overhead_ratio:5.2f}")
        lines.append(same_results(reduced, old, args.bins))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
