"""From a deposit back to the drop: synthetic deposits, the identifiability map, coverage, timing.

`reduced.fit_rings` inverts the reduced model for one deposit; this module asks how well it
can: `identifiability_map` fits the exact rings of a scene (no noise: the median data set)
for a number of visible rings and a radius uncertainty and reports how wide the intervals
are; `coverage` draws noisy ring sets and counts how often the intervals hold the truth
(alpha given), `coverage_alpha_unknown` does so over drops of every alpha with the default
fit; `synthetic_deposit_image` renders a seeded photograph of a scene's deposit (blur,
noise, an off-centre drop, and a camera's effects: clipping, uneven illumination, tilt,
dust, a scale bar) for `reduced.rings_from_image`, `photograph_check` scores one effect
against the truth (`photograph_table`: the README's table); `benchmark_fit` times the steps.
The report's section 6 (`comparisons.report.fit`) draws the map.
"""

from __future__ import annotations

import functools
import math
import time
import warnings

import numpy as np
import xarray as xr
from scipy import ndimage

import reduced
import reduced.fit
from reduced import Numerics, Scene
from reduced.fit import model_rings
from reduced.image_geometry import elliptic_radius

#: the scene of the paper's Fig. 2, with the paper's alpha: the map's truth
MAP_SCENE = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=100.0)


def true_rings(scene: Scene, rings: int, position: str = "centroid") -> np.ndarray:
    """The outermost `rings` ring radii of a scene (R0), as `fit_rings` models them."""
    positions, count, _, _, usable = model_rings(scene, Numerics(), rings, position)
    if not usable or count < rings:
        raise ValueError(f"the scene has {count} rings, fewer than the {rings} asked for")
    return positions


@functools.lru_cache(maxsize=8)
def _deposit_density(scene: Scene, step: float) -> np.ndarray:
    """The deposit density mu of a scene on bins of `step` (R0) from 0 to 1 + 2 steps."""
    edges = np.arange(0.0, 1.0 + 2.0 * step, step)
    return edges, reduced.deposit_profile(reduced.simulate(scene), edges).values


def synthetic_deposit_image(
    scene: Scene,
    *,
    pixels: int | tuple = 512,
    radius_pixels: float = 200.0,
    center: tuple | None = None,
    blur: float = 1.5,
    noise: float = 0.02,
    dark_rings: bool = False,
    supersample: int = 4,
    saturation: float = 2.0,
    substrate: float | None = None,
    contrast: float | None = None,
    axis_ratio: float = 1.0,
    axis_angle: float = 0.0,
    gradient: float = 0.0,
    vignetting: float = 0.0,
    dust: int = 0,
    scale_bar: bool = False,
    seed: int = 0,
) -> np.ndarray:
    """A top view of a scene's deposit as a camera might record it (values clipped to [0, 1]).

    The deposit density mu of `reduced.deposit_profile` (bins a quarter of a sub-pixel
    wide) is laid out about `center` (x, y in pixels; default a little off the image
    centre) on a grid `supersample` times finer than the pixels, blurred by a Gaussian
    point-spread function of `blur` pixels, turned into optical density 1 - exp(-mu /
    saturation) (a detector that saturates) and integrated over each pixel. The substrate
    is at `substrate` and the deposit changes it by `contrast` times the optical density:
    up (light rings on a dark substrate, default 0.08 + 0.8) or, with `dark_rings`, down
    (default 0.9 - 0.7). The effects of a real photograph, each optional:

    - a tilted camera: the deposit an ellipse of `axis_ratio` (minor / major) whose major
      axis (the true radius, `radius_pixels`) points `axis_angle` degrees from the x axis;
    - uneven illumination, multiplying the intensity: a linear ramp of total relative
      change `gradient` across the frame (along the diagonal) and vignetting, a fall-off by
      `vignetting` from the frame's centre to its corners (quadratic in the distance);
    - `dust` specks (discs of 1.5-5 pixels, light or dark, at random places) and a scale bar
      (`scale_bar`: a white bar 15 % of the width, 1 % high, in the lower right corner);
    - Gaussian noise of `noise`, then clipping to [0, 1] (a substrate above 1 is a clipped,
      saturated background).

    `pixels` is the side, or (height, width). Everything random comes from `seed`.
    """
    height, width = (int(pixels), int(pixels)) if np.ndim(pixels) == 0 else (int(pixels[0]), int(pixels[1]))
    center = (0.53 * width, 0.47 * height) if center is None else center
    coords_x = (np.arange(width * supersample, dtype=np.float32) + 0.5) / supersample - 0.5
    coords_y = (np.arange(height * supersample, dtype=np.float32) + 0.5) / supersample - 0.5
    e = 1.0 - axis_ratio
    e1, e2 = e * math.cos(math.radians(2 * axis_angle)), e * math.sin(math.radians(2 * axis_angle))
    radius = elliptic_radius(
        coords_x[None, :] - np.float32(center[0]), coords_y[:, None] - np.float32(center[1]), e1, e2
    ).astype(np.float32)
    radius /= np.float32(radius_pixels)  # units of R0
    edges, mu = _deposit_density(scene, 1.0 / (4.0 * radius_pixels * supersample))
    index = np.minimum(np.searchsorted(edges, radius, side="right") - 1, mu.size)
    density = np.append(mu, 0.0).astype(np.float32)[index]
    optical = 1.0 - np.exp(-ndimage.gaussian_filter(density, blur * supersample) / saturation)
    optical = optical.reshape(height, supersample, width, supersample).mean(axis=(1, 3))
    rng = np.random.default_rng(seed)
    if dark_rings:
        level = (0.9 if substrate is None else substrate) - (0.7 if contrast is None else contrast) * optical
    else:
        level = (0.08 if substrate is None else substrate) + (0.8 if contrast is None else contrast) * optical
    if gradient or vignetting:
        y, x = np.mgrid[:height, :width].astype(np.float32)
        ramp = ((x - 0.5 * width) / width + (y - 0.5 * height) / height) / 2.0
        corner = (x - 0.5 * width) ** 2 + (y - 0.5 * height) ** 2
        level = level * (1.0 + gradient * ramp) * (1.0 - vignetting * corner / corner.max())
    image = level + rng.normal(0.0, noise, level.shape)
    if dust:
        y, x = np.ogrid[:height, :width]
        for _ in range(int(dust)):
            cx, cy, r = rng.uniform(0, width), rng.uniform(0, height), rng.uniform(1.5, 5.0)
            image[(x - cx) ** 2 + (y - cy) ** 2 <= r * r] = rng.choice([0.0, 1.0])
    if scale_bar:
        bar_h, bar_w = max(2, height // 100), max(8, int(0.15 * width))
        image[height - 4 * bar_h : height - 3 * bar_h, width - bar_w - 3 * bar_h : width - 3 * bar_h] = 1.0
    return np.clip(image, 0.0, 1.0)


def ring_contrasts(scene: Scene, *, radius_pixels: float, blur: float = 1.5, saturation: float = 2.0, contrast=0.8):
    """(true radii in pixels, each ring's contrast): the rings of the photograph `synthetic_deposit_image` draws.

    The radii are the model's ring centroids (`model_rings`, what `rings_from_image`
    measures); a ring's contrast is the prominence of its peak in the noise-free radial
    intensity profile (the deposit blurred and saturated as in the image, times
    `contrast`); divided by the noise it is the ring's contrast-to-noise ratio.
    """
    from scipy.signal import find_peaks  # imported here: scipy.signal takes ~0.4 s to import

    run = reduced.simulate(scene)
    count = reduced.ring_table(run).sizes["ring"]
    radii = model_rings(scene, Numerics(), count, "centroid")[0] * radius_pixels
    step = 1.0 / (8.0 * radius_pixels)
    edges, mu = _deposit_density(scene, step)
    mu = np.concatenate([mu, np.zeros(int(10 * blur * 8.0) + 8)])  # the substrate beyond R0
    profile = contrast * (1.0 - np.exp(-ndimage.gaussian_filter1d(mu, blur * 8.0) / saturation))
    r = (np.arange(mu.size) + 0.5) * step * radius_pixels
    peaks, props = find_peaks(profile, prominence=1e-9)
    contrasts = np.zeros(radii.size)
    # each peak of the blurred profile belongs to the ring nearest it: rings merged by the blur share one
    for j, peak in enumerate(peaks):
        k = int(np.argmin(np.abs(radii - r[peak])))
        if abs(radii[k] - r[peak]) < 3.0 * blur + 2.0:
            contrasts[k] = max(contrasts[k], props["prominences"][j])
    return radii, contrasts


#: the scene of the photographs: the Fig. 2 drop with a pinned line (each ring sharp at its pinning radius)
PHOTO_SCENE = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=math.inf)
#: the photograph of every effect: 640 x 640 pixels, R0 = 250 pixels, blur 1.5 px, noise 0.02
PHOTO_BASE = {"pixels": 640, "radius_pixels": 250.0, "center": (330.3, 297.8), "noise": 0.02, "supersample": 2}
#: each effect of a real photograph: the keywords of `synthetic_deposit_image`, and a file format
PHOTO_EFFECTS = {
    "clean: light rings on a dark substrate": {},
    "dark rings on a light substrate": {"dark_rings": True},
    "saturated background, clipped at white": {"dark_rings": True, "substrate": 1.05, "contrast": 0.6},
    # the light falls by 0.4 x 0.6 = 0.24 across the frame: 3.2 times the strongest ring's contrast (0.076)
    "illumination gradient, 3x the ring contrast": {"substrate": 0.4, "contrast": 0.1, "gradient": 0.6, "noise": 0.005},
    "vignetting, 3x the ring contrast": {"substrate": 0.4, "contrast": 0.1, "vignetting": 0.6, "noise": 0.005},
    "off-centre, cut by the frame": {"center": (425.0, 440.0)},
    "tilted camera, axis ratio 0.95": {"axis_ratio": 0.95, "axis_angle": 30.0},
    "dust specks and a scale bar": {"dust": 40, "scale_bar": True},
    "8-bit RGB JPEG (quality 85)": {"file": "jpeg"},
    "16-bit RGB TIFF": {"file": "tiff16"},
    "16-bit grey PNG": {"file": "png16"},
    "low contrast (rings at CNR 2-6)": {"substrate": 0.3, "contrast": 0.16},
    "all at once (clipped, vignetting, tilt, cut, dust, bar, JPEG)": {
        "dark_rings": True,
        "substrate": 1.05,
        "contrast": 0.6,
        "vignetting": 0.2,
        "axis_ratio": 0.96,
        "axis_angle": -20.0,
        "center": (400.0, 420.0),
        "dust": 30,
        "scale_bar": True,
        "file": "jpeg",
    },
}
#: the goals: the centre within 2 px, each ring of CNR >= 5 within 1 px, weaker rings within 2 stated uncertainties
PHOTO_GOALS = {"centre": 2.0, "radius": 1.0, "cnr": 5.0, "uncertainties": 2.0}


def save_photograph(image: np.ndarray, path, kind: str) -> None:
    """Write a [0, 1] image as a camera would: "jpeg" (8-bit RGB, quality 85), "tiff16" (16-bit RGB), "png16"."""
    from PIL import Image  # imported here: only writing files needs them

    if kind == "jpeg":
        grey = (image * 255).round().astype(np.uint8)
        Image.fromarray(np.stack([grey] * 3, axis=-1)).save(path, format="JPEG", quality=85)
    elif kind == "tiff16":
        import tifffile

        grey = (image * 65535).round().astype(np.uint16)
        tifffile.imwrite(path, np.stack([grey] * 3, axis=-1), photometric="rgb")
    elif kind == "png16":
        Image.fromarray((image * 65535).round().astype(np.uint16)).save(path, format="PNG")
    else:
        raise ValueError(f"kind={kind!r} must be 'jpeg', 'tiff16' or 'png16'")


def photograph_check(effect: str, folder, seed: int = 1) -> dict:
    """`rings_from_image` on the synthetic photograph of one of `PHOTO_EFFECTS`, scored against the truth.

    Returns the centre error (px), the rings in the deposit and their contrast-to-noise
    ratios (the true ring contrast over the noise), the found ring matched to each (within
    a third of the spacing to the next ring), the largest radius error of the rings at CNR
    >= 5, the weaker rings found and whether they are within 2 stated uncertainties,
    spurious rings (matching no true ring), and whether the goals (`PHOTO_GOALS`) are met.
    """
    import os

    options = {**PHOTO_BASE, **PHOTO_EFFECTS[effect]}
    kind = options.pop("file", None)
    image = synthetic_deposit_image(PHOTO_SCENE, seed=seed, **options)
    source = image
    if kind is not None:
        source = os.path.join(os.fspath(folder), f"photo-{seed}.{ {'jpeg': 'jpg', 'tiff16': 'tif'}.get(kind, 'png') }")
        save_photograph(image, source, kind)
    found = reduced.rings_from_image(source)
    contrast = options.get("contrast", 0.7 if options.get("dark_rings") else 0.8)
    truth, contrasts = ring_contrasts(PHOTO_SCENE, radius_pixels=options["radius_pixels"], contrast=contrast)
    cnr = contrasts / options["noise"]
    radii = found["radius_pixels"].values
    uncertainty = found["radius_uncertainty"].values * (
        radii / np.where(found["radius"].values > 0, found["radius"].values, 1)
    )
    gaps = np.abs(np.diff(truth))
    window = np.minimum(np.concatenate([gaps, [np.inf]]), np.concatenate([[np.inf], gaps])) / 3.0
    matched, errors, used = [], [], set()
    for k, r in enumerate(truth):
        j = int(np.argmin(np.abs(radii - r))) if radii.size else -1
        if j >= 0 and abs(radii[j] - r) <= window[k]:
            matched.append(j)
            errors.append(radii[j] - r)
            used.add(j)
        else:
            matched.append(-1)
            errors.append(math.nan)
    errors = np.array(errors)
    strong = cnr >= PHOTO_GOALS["cnr"]
    weak_found = [k for k in range(truth.size) if not strong[k] and matched[k] >= 0]
    weak_ok = all(abs(errors[k]) <= PHOTO_GOALS["uncertainties"] * uncertainty[matched[k]] for k in weak_found)
    centre = options["center"]
    centre_error = math.hypot(found.attrs["center_x"] - centre[0], found.attrs["center_y"] - centre[1])
    strong_errors = np.abs(errors[strong])
    largest = float(np.max(strong_errors)) if strong.any() else math.nan
    spurious = radii.size - len(used)
    return {
        "effect": effect,
        "noise": options["noise"],
        "centre_error": centre_error,
        "axis_ratio": found.attrs["axis_ratio"],
        "true_rings": int(truth.size),
        "strong_rings": int(strong.sum()),
        "strong_found": int(np.sum(strong & (np.array(matched) >= 0))),
        "largest_radius_error": largest,
        "min_strong_cnr": float(cnr[strong].min()) if strong.any() else math.nan,
        "weak_rings": int((~strong).sum()),
        "weak_found": len(weak_found),
        "weak_within_uncertainty": bool(weak_ok),
        "spurious": int(spurious),
        "seconds": found.attrs["seconds"],
        "goals_met": bool(
            centre_error <= PHOTO_GOALS["centre"]
            and np.all(np.isfinite(strong_errors))
            and (not strong.any() or largest <= PHOTO_GOALS["radius"])
            and weak_ok
            and spurious == 0
        ),
    }


def photograph_table(folder, seed: int = 1) -> list[dict]:
    """`photograph_check` of every effect (the README's table)."""
    return [photograph_check(effect, folder, seed) for effect in PHOTO_EFFECTS]


def format_photograph_table(rows: list[dict]) -> str:
    """The table as Markdown: per effect the centre error and the largest radius error at CNR >= 5."""
    lines = [
        "| effect | noise | centre error (px) | rings at CNR >= 5: found / in the deposit (weakest CNR) |"
        " largest radius error at CNR >= 5 (px) | rings at CNR < 5: found (within 2 stated uncertainties) |"
        " spurious rings | goals met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        weak = f"{row['weak_found']} of {row['weak_rings']}" + (
            "" if not row["weak_found"] else (" (yes)" if row["weak_within_uncertainty"] else " (NO)")
        )
        lines.append(
            f"| {row['effect']} | {row['noise']:g} | {row['centre_error']:.2f} |"
            f" {row['strong_found']} / {row['strong_rings']} ({row['min_strong_cnr']:.1f}) |"
            f" {row['largest_radius_error']:.2f} | {weak} | {row['spurious']} |"
            f" {'yes' if row['goals_met'] else 'NO'} |"
        )
    return "\n".join(lines)


def identifiability_map(
    scene: Scene = MAP_SCENE,
    ring_counts=(3, 4, 5, 6, 7),
    sigmas=(1e-3, 3e-3, 1e-2, 3e-2),
    level: float = 0.95,
    progress=None,
) -> xr.Dataset:
    """How well theta_R and C k_ev are determined by n visible rings known to +- sigma.

    Each point fits the scene's exact outermost n rings (the noise-free data set, whose
    intervals are the median ones of noisy data) with uncertainty sigma (R0) and alpha
    given. Returns, over (rings, sigma): the intervals of theta_R and C k_ev, whether an end
    is open (only a bound), ``theta_r_relative_halfwidth`` and ``c_k_ev_decades`` (the
    width of the C k_ev interval in decades), and the model runs and seconds per fit.
    """
    ring_counts, sigmas = tuple(int(n) for n in ring_counts), tuple(float(s) for s in sigmas)
    radii = true_rings(scene, max(ring_counts))
    shape = (len(ring_counts), len(sigmas))
    out = {name: np.full(shape, np.nan) for name in ("tr_lo", "tr_hi", "ck_lo", "ck_hi", "runs", "seconds")}
    flags = {name: np.zeros(shape, dtype=np.int8) for name in ("tr_open", "ck_open")}
    for i, n in enumerate(ring_counts):
        for j, sigma in enumerate(sigmas):
            fit = reduced.fit_rings(
                radii[:n],
                theta_e=scene.theta_e,
                theta_0=scene.theta_0,
                sigma=sigma,
                alpha=scene.alpha,
                C=scene.C,
                level=level,
            )
            lo, hi = fit["lower"], fit["upper"]
            out["tr_lo"][i, j], out["tr_hi"][i, j] = lo.sel(parameter="theta_r"), hi.sel(parameter="theta_r")
            out["ck_lo"][i, j], out["ck_hi"][i, j] = lo.sel(parameter="c_k_ev"), hi.sel(parameter="c_k_ev")
            for key, name in (("tr_open", "theta_r"), ("ck_open", "c_k_ev")):
                flags[key][i, j] = int(fit["lower_open"].sel(parameter=name) or fit["upper_open"].sel(parameter=name))
            out["runs"][i, j] = fit.attrs["model_runs"]
            out["seconds"][i, j] = fit.attrs["fit_seconds"]
            if progress:
                progress.update()
    dims = ("rings", "sigma")
    c_k_ev = scene.C * scene.k_ev
    return xr.Dataset(
        {
            "theta_r_lower": (dims, out["tr_lo"], {"units": "rad"}),
            "theta_r_upper": (dims, out["tr_hi"], {"units": "rad"}),
            "c_k_ev_lower": (dims, out["ck_lo"], {"units": "1"}),
            "c_k_ev_upper": (dims, out["ck_hi"], {"units": "1"}),
            "theta_r_open": (dims, flags["tr_open"], {"long_name": "1: only a bound on theta_R"}),
            "c_k_ev_open": (dims, flags["ck_open"], {"long_name": "1: only a bound on C k_ev"}),
            "theta_r_relative_halfwidth": (
                dims,
                0.5 * (out["tr_hi"] - out["tr_lo"]) / scene.theta_r,
                {"units": "1", "long_name": "half the theta_R interval over theta_R"},
            ),
            "c_k_ev_decades": (
                dims,
                np.log10(out["ck_hi"] / out["ck_lo"]),
                {"units": "1", "long_name": "width of the C k_ev interval in decades"},
            ),
            "model_runs": (dims, out["runs"], {"units": "1"}),
            "fit_seconds": (dims, out["seconds"], {"units": "s"}),
        },
        coords={
            "rings": (("rings",), np.array(ring_counts), {"long_name": "visible rings (outermost n)"}),
            "sigma": (("sigma",), np.array(sigmas), {"units": "R0", "long_name": "radius uncertainty"}),
        },
        attrs={
            **scene.as_attrs(),
            "c_k_ev": c_k_ev,
            "confidence_level": level,
            "interval_method": "profile likelihood (reduced.fit_rings), noise-free rings",
        },
    )


def coverage(
    scene: Scene = MAP_SCENE, rings: int = 5, sigma: float = 3e-3, draws: int = 50, level: float = 0.68, seed: int = 1
) -> dict:
    """How often the intervals of `fit_rings` hold the truth, over noisy ring sets.

    Each draw adds Gaussian noise of `sigma` (R0) to the scene's outermost `rings` rings
    and fits them (alpha and C given). Returns the fraction of draws whose interval holds
    theta_R and C k_ev, the binomial standard error of the nominal rate, the draws the
    model refused and the median seconds and model runs per fit.
    """
    truth = true_rings(scene, rings)
    rng = np.random.default_rng(seed)
    hits = np.zeros(2)
    refused, seconds, runs = 0, [], []
    targets = (scene.theta_r, scene.C * scene.k_ev)
    for _ in range(draws):
        radii = truth + rng.normal(0.0, sigma, rings)
        try:
            fit = reduced.fit_rings(
                radii,
                theta_e=scene.theta_e,
                theta_0=scene.theta_0,
                sigma=sigma,
                alpha=scene.alpha,
                C=scene.C,
                level=level,
            )
        except ValueError:
            refused += 1  # noise made a set the model cannot produce: counted as a miss
            continue
        for k, name in enumerate(("theta_r", "c_k_ev")):
            lo, hi = fit["lower"].sel(parameter=name).item(), fit["upper"].sel(parameter=name).item()
            hits[k] += lo <= targets[k] <= hi
        seconds.append(fit.attrs["fit_seconds"])
        runs.append(fit.attrs["model_runs"])
    return {
        "rings": rings,
        "sigma": sigma,
        "draws": draws,
        "level": level,
        "theta_r": hits[0] / draws,
        "c_k_ev": hits[1] / draws,
        "binomial_error": math.sqrt(level * (1.0 - level) / draws),
        "refused": refused,
        "median_seconds": float(np.median(seconds)) if seconds else math.nan,
        "median_runs": float(np.median(runs)) if runs else math.nan,
    }


def coverage_alpha_unknown(draws: int = 100, rings: int = 6, sigma: float = 3e-3, level: float = 0.95, seed: int = 7):
    """How often `fit_rings`'s default (alpha unknown, fitted) intervals hold the truth.

    Each draw is a drop with theta_e = theta_0 = 0.4: theta_R uniform in [0.1, 0.32], C k_ev
    log-uniform in [3e-3, 3e-2], alpha log-uniform in [30, 1e4] or (one draw in four) a
    pinned line; drops with fewer than `rings` rings are drawn again. Its outermost rings
    get Gaussian noise of `sigma` (R0) and are fitted with alpha unknown. Returns the
    fraction of draws whose interval holds theta_R, C k_ev and both, the draws the model
    refused (counted as misses), how many fits said alpha was not determined, and the
    median and largest seconds per fit.
    """
    rng = np.random.default_rng(seed)
    hits = np.zeros(3)
    refused, undetermined, seconds = 0, 0, []
    for _ in range(draws):
        while True:
            alpha = math.inf if rng.uniform() < 0.25 else 10.0 ** rng.uniform(math.log10(30.0), 4.0)
            scene = Scene(
                theta_0=0.4,
                theta_e=0.4,
                theta_r=rng.uniform(0.1, 0.32),
                k_ev=10.0 ** rng.uniform(math.log10(3e-3), math.log10(3e-2)) / 10.0,
                C=10.0,
                alpha=alpha,
            )
            positions, count, _, _, usable = model_rings(scene, Numerics(), rings, "centroid")
            if usable and count >= rings:
                break
        radii = positions + rng.normal(0.0, sigma, rings)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", reduced.fit.AlphaUndeterminedWarning)
                fit = reduced.fit_rings(radii, theta_e=0.4, sigma=sigma, level=level)
        except ValueError:
            refused += 1
            continue
        undetermined += any(issubclass(w.category, reduced.fit.AlphaUndeterminedWarning) for w in caught)
        inside = []
        for name, value in (("theta_r", scene.theta_r), ("c_k_ev", scene.C * scene.k_ev)):
            low, high = fit["lower"].sel(parameter=name).item(), fit["upper"].sel(parameter=name).item()
            inside.append(low <= value <= high)
        hits += [inside[0], inside[1], inside[0] and inside[1]]
        seconds.append(fit.attrs["fit_seconds"])
    return {
        "draws": draws,
        "rings": rings,
        "sigma": sigma,
        "level": level,
        "theta_r": hits[0] / draws,
        "c_k_ev": hits[1] / draws,
        "both": hits[2] / draws,
        "refused": refused,
        "alpha_undetermined": undetermined,
        "median_seconds": float(np.median(seconds)) if seconds else math.nan,
        "max_seconds": float(np.max(seconds)) if seconds else math.nan,
    }


def benchmark_fit(repeats: int = 5, image_pixels: int = 2048) -> dict:
    """Wall time of a two-parameter fit with intervals, its model runs, the alpha-unknown fit and the image step.

    The fit: the Fig. 2 scene's five outermost rings with 0.3 % noise (theta_R and C k_ev
    free, alpha = 100 given), median of `repeats` after one warm-up. The default fit: six
    rings of the scene with alpha = 300, alpha unknown (fitted), median CPU time of this
    process (the wall time on a shared machine measures the neighbours too). The image: a
    synthetic `image_pixels`-square top view, median of `repeats` calls of
    `rings_from_image` (the centre and ellipse found, not given).
    """
    scene = MAP_SCENE
    radii = true_rings(scene, 5) + np.random.default_rng(3).normal(0.0, 3e-3, 5)
    options = {"theta_e": scene.theta_e, "sigma": 3e-3, "alpha": scene.alpha}
    reduced.fit_rings(radii, **options)  # warm-up: loads the compiled kernel
    fits = []
    for _ in range(repeats):
        start = time.perf_counter()
        fit = reduced.fit_rings(radii, **options)
        fits.append(time.perf_counter() - start)
    six = true_rings(scene.replace(alpha=300.0), 6) + np.random.default_rng(2).normal(0.0, 3e-3, 6)
    unknown, unknown_cpu = [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", reduced.fit.AlphaUndeterminedWarning)
            default = reduced.fit_rings(six, theta_e=scene.theta_e, sigma=3e-3)
        unknown.append(time.perf_counter() - start)
        unknown_cpu.append(time.process_time() - cpu)
    image = synthetic_deposit_image(
        scene.replace(alpha=math.inf), pixels=image_pixels, radius_pixels=0.4 * image_pixels, supersample=1
    )
    reduced.rings_from_image(image)  # warm-up: imports scipy.signal
    images = []
    for _ in range(repeats):
        start = time.perf_counter()
        found = reduced.rings_from_image(image)
        images.append(time.perf_counter() - start)
    return {
        "fit_seconds": float(np.median(fits)),
        "fit_seconds_max": float(np.max(fits)),
        "model_runs": int(fit.attrs["model_runs"]),
        "seconds_per_run": float(np.median(fits)) / int(fit.attrs["model_runs"]),
        "alpha_unknown_seconds": float(np.median(unknown)),
        "alpha_unknown_cpu_seconds": float(np.median(unknown_cpu)),
        "alpha_unknown_cpu_max": float(np.max(unknown_cpu)),
        "alpha_unknown_runs": int(default.attrs["model_runs"]),
        "image_pixels": image_pixels,
        "image_seconds": float(np.median(images)),
        "image_seconds_max": float(np.max(images)),
        "image_rings": int(found.attrs["ring_count"]),
        "repeats": repeats,
    }


def format_benchmark(result: dict) -> str:
    """The benchmark as a few lines of text."""
    return "\n".join(
        [
            f"two-parameter fit with {100 * 0.95:g} % profile-likelihood intervals (5 rings, theta_R and C k_ev):",
            f"  {result['fit_seconds']:.3f} s median (max {result['fit_seconds_max']:.3f} s over {result['repeats']}),"
            f" {result['model_runs']} model runs ({1e3 * result['seconds_per_run']:.2f} ms per run with overhead)",
            "the default fit, alpha unknown (6 rings, theta_R, C k_ev and alpha):",
            f"  {result['alpha_unknown_cpu_seconds']:.3f} s CPU median (max {result['alpha_unknown_cpu_max']:.3f} s;"
            f" {result['alpha_unknown_seconds']:.3f} s wall), {result['alpha_unknown_runs']} model runs",
            f"rings_from_image on {result['image_pixels']} x {result['image_pixels']} pixels"
            " (centre and ellipse found):",
            f"  {result['image_seconds']:.3f} s median (max {result['image_seconds_max']:.3f} s),"
            f" {result['image_rings']} rings found",
        ]
    )
