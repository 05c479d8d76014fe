"""``multiring fit``: from measured ring radii, or a photograph of the deposit, back to the drop."""

from __future__ import annotations

import argparse
import math

import numpy as np

from reduced import fit_rings, rings_from_image
from reduced.contract import write_netcdf
from reduced.fit import RING_POSITIONS
from reduced.units import format_length, to_si

from .options import DROP_HELP, add_scene_arguments, output_folder

#: the SI drop options `fit` uses: the radius (R0) and the cut-off length (which gives C)
_USED_DROP = ("radius", "cutoff_length")


def _lengths(option: str, text: str) -> tuple[np.ndarray, bool]:
    """Comma-separated lengths: all plain numbers (units of R0), or all with units (metres)."""
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise ValueError(f"{option} {text!r} holds no number")
    plain = []
    for item in items:
        try:
            plain.append(float(item))
        except ValueError:
            plain.append(None)
    if all(v is not None for v in plain):
        return np.array(plain), False
    lengths = [to_si(option, item, "length", need_units=True) for item, v in zip(items, plain) if v is None]
    if any(v is not None for v in plain):
        raise ValueError(f"{option} {text!r} mixes plain numbers (R0) and lengths with units; give all one way")
    return np.array(lengths), True


def _centre(text: str) -> np.ndarray:
    """--center X,Y: two plain numbers, pixels."""
    items = [item.strip() for item in text.split(",")]
    try:
        values = np.array([float(item) for item in items])
    except ValueError:
        values = np.array([])
    if values.size != 2 or not np.isfinite(values).all():
        raise ValueError(f"--center {text!r} must be two numbers X,Y in pixels (x the column, y the row)")
    return values


def _given_c_or_k_ev(args: argparse.Namespace, r0_metres: float | None) -> tuple:
    """(C, k_ev) as given: at most one; C from --cutoff-length with --radius."""
    C, k_ev = args.C, args.k_ev
    if args.drop_cutoff_length is not None:
        if r0_metres is None:
            raise ValueError("--cutoff-length gives C = ln(R0/2 epsilon) - 1 only with --radius")
        if C is not None:
            raise ValueError("--C and --cutoff-length both give C; give one")
        epsilon = to_si("--cutoff-length", args.drop_cutoff_length, "length", need_units=True)
        C = math.log(r0_metres / (2.0 * epsilon)) - 1.0
        if not C > 0:
            raise ValueError(
                f"--cutoff-length {args.drop_cutoff_length} gives C = {C:.3g} <= 0 for R0 = {r0_metres:g} m"
            )
    return C, k_ev


def _refuse_unused(args: argparse.Namespace) -> None:
    if args.theta_r is not None:
        raise ValueError("--theta-r is what fit estimates; leave it out")
    if args.theta_e is None:
        raise ValueError("--theta-e is needed: the rings give theta_R relative to the equilibrium angle")
    unused = [name for name in DROP_HELP if name not in _USED_DROP and getattr(args, f"drop_{name}") is not None]
    if unused or args.drop_file is not None:
        name = "--drop" if not unused else "--" + unused[0].replace("_", "-")
        raise ValueError(
            f"{name} is not used by fit: the rings give C k_ev; of a drop in SI units fit takes --radius (R0)"
            " and --cutoff-length (which gives C)"
        )
    if args.fit_alpha and args.alpha is not None:
        raise ValueError("--alpha and --fit-alpha: give alpha, or let the fit estimate it (the default), not both")


def _inputs(args: argparse.Namespace) -> dict:
    """The radii, their uncertainty, R0 and the image rings the options name."""
    if args.photo is not None:
        if args.image is not None:
            raise ValueError(f"the image is given twice: {args.photo!r} and --image {args.image!r}")
        args.image = args.photo
    if (args.rings is None) == (args.image is None):
        raise ValueError("give the rings either as --rings R1,R2,... (outermost first) or as an image FILE")
    r0_metres = None if args.drop_radius is None else to_si("--radius", args.drop_radius, "length", need_units=True)
    image_rings = None
    if args.rings is not None:
        radii, si = _lengths("--rings", args.rings)
        if args.pixel_size is not None or args.center is not None:
            raise ValueError("--pixel-size and --center belong to --image")
        # plain numbers are in R0; lengths with units in metres, scaled by --radius (or R0 fitted)
        R0 = (r0_metres if r0_metres is not None else "fit") if si else None
        unit_r0 = r0_metres if si and r0_metres is not None else (radii[0] if si else 1.0)
        units = "m" if si else None
    else:
        center = None
        if args.center is not None:
            center = _centre(args.center)
        pixel = None if args.pixel_size is None else to_si("--pixel-size", args.pixel_size, "length", need_units=True)
        if r0_metres is not None and pixel is None:
            raise ValueError("--radius with --image needs --pixel-size to turn pixels into lengths")
        image_rings = rings_from_image(args.image, pixel_size=pixel, center=center)
        if image_rings.attrs["ring_count"] < 2:
            raise ValueError(
                f"{args.image}: the image is too poor to fit: {image_rings.attrs['message']}"
                + ("" if image_rings.attrs["ring_count"] == 0 else " (a fit needs at least 2 rings)")
            )
        radii = image_rings["radius"].values
        R0 = r0_metres if r0_metres is not None else "fit"
        unit_r0 = r0_metres if r0_metres is not None else radii[0]
        units = image_rings["radius"].attrs["units"]
    sigma = None
    if args.sigma is not None:
        sigma, si_sigma = _lengths("--sigma", args.sigma)
        if not si_sigma:
            sigma = sigma * unit_r0  # plain: units of R0
        elif R0 is None:
            raise ValueError("--sigma has units but --rings are in R0: give both in R0 or both with units")
        if sigma.size == 1:
            sigma = float(sigma[0])
    elif image_rings is not None:
        sigma = image_rings["radius_uncertainty"].values
    resolution = None
    if args.resolution is not None:
        value, si_resolution = _lengths("--resolution", args.resolution)
        resolution = float(value[0]) * (1.0 if si_resolution else unit_r0)
    return {
        "units": units,
        "radii": radii,
        "sigma": sigma,
        "R0": R0,
        "r0_metres": r0_metres,
        "resolution": resolution,
        "image_rings": image_rings,
    }


def format_image_rings(name: str, rings) -> str:
    """What the image gave: the centre, the ellipse, and each ring's radius with its uncertainty."""
    a = rings.attrs
    tilt = (
        f"; the rings are ellipses of axis ratio {a['axis_ratio']:.4f} (major axis at {a['major_axis_angle']:.1f} deg,"
        f" a camera tilted by {a['tilt_angle']:.1f} deg): radii along the major axis"
        if a["axis_ratio"] < 0.9995
        else "; the rings are circles (axis ratio > 0.9995)"
    )
    units = rings["radius"].attrs["units"]
    si = units == "m"
    where = ""
    if si and "pixel_size" in a:
        size = float(a["pixel_size"])
        where = (
            f" = ({format_length(a['center_x'] * size)}, {format_length(a['center_y'] * size)}) from the image's"
            f" top-left corner ({format_length(size)} pixels)"
        )
    lines = [
        f"{name}: {a['message']}",
        f"centre ({a['center_x']:.2f}, {a['center_y']:.2f}) px{where}, {a['center_source']}{tilt}",
        f"{a['polarity']}, background {a['background']:.3g}, noise {a['noise']:.3g}"
        f" ({100 * a['clipped_fraction']:.1f} % clipped, {100 * a['masked_fraction']:.1f} % masked as dust or marks)",
        f"{'ring':>5} {'radius (px)':>12} {'+-':>6} {'radius':>11} {'+-':>10} {'' if si else 'units':<5} {'CNR':>6}",
    ]
    for k in range(rings.sizes["ring"]):
        px = float(rings["radius_pixels"][k])
        value, error = float(rings["radius"][k]), float(rings["radius_uncertainty"][k])
        shown = (
            f"{format_length(value):>11} {format_length(error):>10} {'':<5}"
            if si
            else f"{value:>11.5g} {error:>10.3g} {units:<5}"
        )
        lines.append(
            f"{k + 1:>5} {px:>12.2f} {error / value * px:>6.2f} {shown} {float(rings['contrast_to_noise'][k]):>6.1f}"
        )
    return "\n".join(lines)


def r0_text(value: float, units: str) -> str:
    """R0 in mm or um when in metres, else with its units."""
    return format_length(value) if units == "m" else f"{value:.6g} {units}"


def format_fit(fit) -> str:
    """The estimates with their intervals, one line each (angles in degrees for rings measured in
    metres, else in rad), and what is and is not determined."""
    level = fit.attrs["confidence_level"]
    si = fit["R0"].attrs.get("units") == "m"
    lines = [f"{'parameter':>10} {'estimate':>11} {f'{100 * level:g} % interval':>26}  {'role':<8} units"]
    for name in fit["parameter"].values:
        row = fit.sel(parameter=name)
        units = str(row["parameter_units"].values)
        scale = 1.0
        if units == "rad" and si:  # a drop measured in SI: its angle in degrees, as at the bench
            scale, units = 180.0 / math.pi, "deg"
        low = "..." if int(row["lower_open"]) else f"{scale * float(row['lower']):.5g}"
        high = "..." if int(row["upper_open"]) else f"{scale * float(row['upper']):.5g}"
        lines.append(
            f"{name:>10} {scale * float(row['estimate']):>11.5g} {f'[{low}, {high}]':>26}  {str(row['role'].values):<8}"
            f" {units}"
        )
    lines.append("('...': only a bound, the profile stays below the threshold to the search limit)")
    lines.append("")
    lines.extend(fit.attrs["identifiability"].splitlines())
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Fit the rings; print the estimates; write fit.nc and fit.png (and image_rings.nc, rings.png)."""
    _refuse_unused(args)
    out = output_folder(args.out)
    given = _inputs(args)
    C, k_ev = _given_c_or_k_ev(args, given["r0_metres"])
    if args.surface < 0:
        raise ValueError(f"--surface {args.surface} must be >= 0")
    # scene options not given keep fit_rings' defaults (the Scene's)
    options = {} if args.friction is None else {"friction": args.friction}
    if args.alpha is not None:
        options["alpha"] = args.alpha  # else fitted: alpha unknown
    image_rings = given["image_rings"]
    if image_rings is not None:
        print(format_image_rings(args.image, image_rings))
    fit = fit_rings(
        given["radii"],
        theta_e=args.theta_e,
        theta_0=args.theta_0,
        sigma=given["sigma"],
        R0=given["R0"],
        C=C,
        k_ev=k_ev,
        ring_position=args.ring_position,
        resolution=given["resolution"],
        level=args.level,
        surface=0 if args.no_figure else args.surface,
        units=given["units"],
        **options,
    )
    print(
        f"{fit.sizes['ring']} rings, R0 = {r0_text(float(fit['R0']), fit['R0'].attrs['units'])}"
        f" ({fit.attrs['R0_source']}), sigma {fit.attrs['sigma_source']}"
    )
    print(format_fit(fit))
    print(
        f"{fit.attrs['model_runs']} model runs in {fit.attrs['fit_seconds']:.2f} s"
        f" ({fit.attrs['interval_method']}: {fit.attrs['interval_method_reason']})"
    )
    written = [out / "fit.nc"]
    write_netcdf(fit, out / "fit.nc")
    if image_rings is not None:
        write_netcdf(image_rings, out / "image_rings.nc")
        written.append(out / "image_rings.nc")
    if not args.no_figure:
        # imported here: matplotlib costs ~0.5 s of start-up, which --no-figure should not pay
        from reduced.plotting import plot_fit, plot_image_rings

        plot_fit(fit, out / "fit.png", image_rings=image_rings)
        written.append(out / "fit.png")
        if image_rings is not None:
            plot_image_rings(args.image, image_rings, out / "rings.png")
            written.append(out / "rings.png")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def register(subparsers) -> None:
    """Add ``fit``."""
    parser = subparsers.add_parser(
        "fit",
        # --alpha is given again below: unknown (fitted) by default, not the scene's default
        conflict_handler="resolve",
        help="from ring radii or a photograph of a deposit back to the drop: theta_R and C k_ev with intervals",
        description="Estimate the receding angle theta_R, C k_ev (C and k_ev enter only as their product) and "
        "alpha (unless --alpha gives it) from measured ring radii or a top-view image of the deposit, with "
        "profile-likelihood intervals and what the rings do and do not determine. Writes fit.nc, fit.png (and "
        "image_rings.nc and rings.png, the detected rings over the image) into --out. Scene options not fitted "
        "(--theta-e, --theta-0, --alpha, --friction, --C or --k-ev) are taken as given; of a drop in SI units, "
        "--radius is R0 and --cutoff-length gives C.",
    )
    add_scene_arguments(parser)
    parser.add_argument(
        "--alpha",
        dest="alpha",
        type=float,
        default=None,
        metavar="ALPHA",
        help="stick friction, when known (inf: a pinned line); default: unknown, fitted from creeping to pinned",
    )
    parser.add_argument("photo", nargs="?", metavar="IMAGE", help="a top-view image of the deposit (as --image)")
    group = parser.add_argument_group("the deposit")
    group.add_argument(
        "--rings",
        metavar="R1,R2,...",
        help="ring radii, outermost first: plain numbers in R0, or lengths with units (1mm,0.72mm,...)",
    )
    group.add_argument("--image", metavar="FILE", help="a top-view image of the deposit (PNG, TIFF or JPEG)")
    group.add_argument("--pixel-size", metavar="QUANTITY", help="length of one pixel of --image, e.g. 2um")
    group.add_argument("--center", metavar="X,Y", help="centre of the deposit in --image (pixels); default: found")
    group.add_argument(
        "--sigma",
        metavar="S[,S2,...]",
        help="uncertainty of the radii, one or one per ring (R0, or with units); default: the image's per ring,"
        " else 0.01 R0 (an assumption)",
    )
    group.add_argument(
        "--resolution",
        metavar="DR",
        help="smallest ring spacing the measurement resolves (R0, or with units); a model with a wider-spaced"
        " ring inside the measured ones is penalised (default: unseen inner rings are not used)",
    )
    fit = parser.add_argument_group("the fit")
    fit.add_argument(
        "--fit-alpha",
        action="store_true",
        help="estimate alpha (the default unless --alpha gives it: the intervals then include its uncertainty)",
    )
    fit.add_argument(
        "--ring-position",
        choices=RING_POSITIONS,
        default="centroid",
        help="what a measured ring is: the centroid of the ring's solute or the pinning radius (default: %(default)s)",
    )
    fit.add_argument(
        "--level", type=float, default=0.95, help="confidence level of the intervals (default: %(default)g)"
    )
    fit.add_argument(
        "--surface",
        type=int,
        default=31,
        help="points per axis of the chi2 surface drawn in fit.png (default: %(default)s; 0: none)",
    )
    parser.add_argument("--out", default="multiring-out", help="output folder (default: %(default)s)")
    parser.add_argument("--no-figure", action="store_true", help="skip the figure (and the chi2 surface)")
    parser.set_defaults(func=command)
