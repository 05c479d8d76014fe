"""`rings_from_image`: the ring radii of a dried deposit from a top-view photograph.

The image (an array, or a PNG/TIFF/JPEG file read by `image_read`, 8- or 16-bit, grey or
colour) is reduced to one greyscale channel. Pixels clipped at the exposure's ends are
marked and left out; the pixel noise is read from differences of neighbouring unclipped
pixels (`image_geometry.pixel_noise`), which survives clipping and smooth illumination.
The centre and the ellipse of a tilted camera come from the rings themselves
(`image_geometry.find_geometry`: the radial-symmetry centre of the band-passed image,
refined to the sharpest azimuthal profile). The azimuthal mean about that centre, in
radii along the ellipse's major axis, is a radial profile with a standard error per bin;
pixels that stand far out of their annulus (dust, a scale bar, a frame) are masked and the
profile is taken again. The deposit's polarity (light on dark or dark on light) is the
sign of the band-passed profile's skewness: rings are narrow excesses of solute. The rings
are the profile's peaks (`scipy.signal.find_peaks`, with a prominence of several standard
errors and of a fraction of the strongest ring's). Each ring's radius is the area-weighted
centroid of the peak's upper half: the peak itself for a sharp ring, the middle of a band
for a line that crept while stuck, which is what `fit_rings` compares with
(``ring_position="centroid"``).

An error of the centre by d pixels moves every pixel of a ring by d cos(phi): the
azimuthal mean broadens, but its centroid moves only by ~d^2 / 2r, so radii do not need
a sub-pixel centre.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import xarray as xr
from scipy import ndimage

from . import units as _units
from .contract import check_range, package_version
from .image_geometry import clipped_mask, ellipse_axes, elliptic_radius, find_geometry, pixel_noise
from .image_read import load_image

#: rings must stand out of the profile by this many standard errors
DEFAULT_PROMINENCE = 5.0
#: and by this fraction of the strongest ring's prominence, so that a noise-free image's ripples are not rings
RELATIVE_PROMINENCE = 0.02
#: radial bins per pixel of the azimuthal profile
BINS_PER_PIXEL = 2
#: the uncertainty no ring radius goes below (pixels): the pixel grid's, for a centroid over pixels
RADIUS_FLOOR = 0.2
#: a ring's base (its prominence's reference) is looked for within this distance of its peak (pixels)
BASE_WINDOW = 25.0
#: the fraction of an annulus that must lie inside the image (and off masked pixels) for the profile
MIN_ANNULUS_FRACTION = 0.3
#: pixels this many noise deviations from their annulus (after smooth illumination is removed) are masked
OUTLIER_DEVIATIONS = 6.0
#: the profile's smoothing allowed (pixels): 0 (none) or in this range
SMOOTHING_RANGE = (0.05, 50.0)
#: the largest prominence (standard errors) and ring width (pixels) asked for
MAX_PROMINENCE = 1e6


def _azimuthal_profile(signal: np.ndarray, centre, ellipse=(0.0, 0.0), mask=None, noise: float = 0.0) -> tuple:
    """Mean, standard error and pixel count of the signal on annuli of 1/BINS_PER_PIXEL pixel.

    Radii are along the major axis of `ellipse` (e1, e2) about `centre`; pixels in `mask`
    are left out. The standard error is the annulus' spread over the root of its count, at
    least `noise` over it (a clipped annulus has no spread but is no more certain). Annuli
    with less than `MIN_ANNULUS_FRACTION` of their pixels are dropped from the outside in.
    """
    rows, cols = np.ogrid[: signal.shape[0], : signal.shape[1]]
    radius = elliptic_radius(
        (cols - centre[0]).astype(np.float32), (rows - centre[1]).astype(np.float32), *ellipse
    ).astype(np.float32)
    full_index = (radius * BINS_PER_PIXEL).astype(np.intp).ravel()
    index, values = full_index, signal.ravel()
    if mask is not None and mask.any():
        keep = ~mask.ravel()
        index, values = index[keep], values[keep]
    size = int(full_index.max()) + 1
    counts = np.bincount(index, minlength=size)
    sums = np.bincount(index, weights=values, minlength=size)
    squares = np.bincount(index, weights=values * values, minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = sums / counts
        variance = np.maximum(squares / counts - mean**2, 0.0) * counts / np.maximum(counts - 1, 1)
        error = np.sqrt(np.maximum(variance, noise**2) / counts)
    r = (np.arange(counts.size) + 0.5) / BINS_PER_PIXEL
    # keep annuli that lie enough inside the image (a full annulus has 2 pi r / bins pixels, 1/q more on an ellipse)
    full = 2.0 * math.pi * r / BINS_PER_PIXEL / ellipse_axes(*ellipse)[0]
    keep = (counts >= 3) & (counts >= MIN_ANNULUS_FRACTION * full)
    last = int(np.flatnonzero(keep)[-1]) + 1 if keep.any() else 0
    r, mean, error, counts = r[:last], mean[:last], error[:last], counts[:last]
    # near the centre an annulus can miss every pixel centre: interpolate it, with no weight
    empty = counts < 2
    if empty.any() and (~empty).any():
        mean[empty] = np.interp(r[empty], r[~empty], mean[~empty])
        error[empty] = np.inf
    return r, mean, error, counts


def _outliers(signal: np.ndarray, centre, ellipse, profile, noise: float, clipped: np.ndarray) -> np.ndarray:
    """Pixels far out of their annulus once smooth illumination is removed: dust, a scale bar, the frame."""
    r, mean = profile[0], profile[1]
    if r.size < 2 or not noise > 0:
        return clipped
    rows, cols = np.ogrid[: signal.shape[0], : signal.shape[1]]
    radius = elliptic_radius((cols - centre[0]).astype(np.float32), (rows - centre[1]).astype(np.float32), *ellipse)
    residual = (signal - np.interp(radius, r, mean)).astype(np.float32)
    residual[clipped] = 0.0
    local = residual - ndimage.uniform_filter(residual, 17)  # a 17-pixel box: smooth illumination only
    mask = np.abs(local) > OUTLIER_DEVIATIONS * noise
    return ndimage.binary_dilation(mask, iterations=2) | clipped


def _ring_centroids(r, mean, error, peaks, left, right, level):
    """Area-weighted centroid of each peak's upper half (above its half-prominence level)."""
    radii = np.empty(peaks.size)
    spread = np.empty(peaks.size)
    for k in range(peaks.size):
        lo = max(int(math.floor(left[k])), 0)
        hi = min(int(math.ceil(right[k])) + 1, r.size)
        rr = r[lo:hi]
        q = np.clip(mean[lo:hi] - level[k], 0.0, None)
        total = float(q @ rr)
        if total <= 0:
            radii[k], spread[k] = r[peaks[k]], math.inf
            continue
        c = float(q @ rr**2) / total
        radii[k] = c
        # the centroid's standard error from the profile's, bin by bin
        weights = (rr * (rr - c) / total) ** 2
        errors = error[lo:hi]
        known = np.isfinite(errors)
        spread[k] = math.sqrt(float(weights[known] @ errors[known] ** 2)) if known.all() else math.inf
    return radii, spread


def rings_from_image(
    image,
    *,
    pixel_size=None,
    center=None,
    tilt: bool = True,
    prominence: float = DEFAULT_PROMINENCE,
    min_width: float = 1.0,
    smoothing: float = 0.5,
) -> xr.Dataset:
    """Detect the rings of a dried deposit in a top-view image.

    Parameters
    ----------
    image : array_like, str or path
        A greyscale (H, W) or colour (H, W, 3|4) array (integer, float or boolean), or an
        image file (PNG, TIFF, JPEG, ...). Rings darker than the substrate and rings lighter
        than it both work; clipped backgrounds, uneven illumination, dust and a scale bar
        are tolerated (see the module docstring).
    pixel_size : float or str, optional
        The length of one pixel: metres, or a quantity such as "2um". Without it, radii
        are in pixels.
    center : (x, y), optional
        The deposit's centre in pixels (x the column, y the row, from the top-left pixel's
        centre), inside the image; found from the rings when not given.
    tilt : bool
        Fit the ellipse of a tilted camera (axis ratio down to 0.8) and measure radii along
        its major axis; False takes the rings as circles.
    prominence : float
        How far a ring must stand out of the radial profile, in standard errors of the
        profile (and at least 2 % of the strongest ring's prominence); in (0, 1e6].
    min_width : float
        Smallest width of a ring at half its prominence (pixels), in [0, the image's side].
    smoothing : float
        Gaussian smoothing of the profile before the peak search (pixels): 0 (none) or in
        [0.05, 50].

    Returns
    -------
    xarray.Dataset
        Over ``ring`` (outermost first): ``radius``, ``radius_uncertainty`` (standard
        error from the profile's noise, at least 0.2 pixel), ``radius_pixels``,
        ``prominence``, ``contrast_to_noise`` (prominence over the pixel noise), ``width``;
        over ``r``: the azimuthal ``profile`` (background subtracted, deposit positive)
        and ``profile_error``. Attributes: ``center_x``, ``center_y``, ``center_source``,
        ``axis_ratio`` and ``major_axis_angle`` (degrees from the x axis) of the rings'
        ellipse, ``tilt_angle`` (arccos of the axis ratio, degrees), ``polarity``,
        ``background``, ``noise``, ``clipped_fraction``, ``masked_fraction``,
        ``ring_count``, ``message`` (what was found, or why nothing was), ``seconds``.
    """
    start = time.perf_counter()
    data, source = load_image(image)
    unit, metres = _pixel_length(pixel_size)
    prominence = check_range("prominence", prominence, 0.0, MAX_PROMINENCE, low_open=True)
    min_width = check_range("min_width", min_width, 0.0, float(max(data.shape)))
    smoothing = check_range("smoothing", smoothing, 0.0, SMOOTHING_RANGE[1])
    if 0.0 < smoothing < SMOOTHING_RANGE[0]:
        raise ValueError(
            f"smoothing={smoothing!r} is outside the allowed range: 0 (none) or [{SMOOTHING_RANGE[0]:g},"
            f" {SMOOTHING_RANGE[1]:g}] pixels"
        )
    if not isinstance(tilt, (bool, np.bool_)):
        raise TypeError(f"tilt={tilt!r} must be True or False")
    given = None if center is None else _check_centre(center, data.shape)

    clipped = clipped_mask(data)
    noise = pixel_noise(data, clipped)
    background = float(np.median(_border(data)))
    substrate = {
        "source": source,
        "shape": data.shape,
        "background": background,
        "noise": noise,
        "clipped_fraction": float(clipped.mean()),
    }
    geometry = find_geometry(data, clipped, given, bool(tilt))
    if geometry is None:
        message = "no rings: nothing in the image stands out of the background (uniform within its noise)"
        found = _Found(
            **substrate, polarity=1.0, centre=(math.nan, math.nan), center_source="not found", message=message
        )
        return _result(found, unit, metres, start)
    centre, ellipse, center_source = geometry
    r, mean, error, counts = _azimuthal_profile(data, centre, ellipse, clipped, noise)
    polarity = _polarity(mean, counts)
    signal = polarity * (data - background)
    mask = _outliers(signal, centre, ellipse, (r, polarity * (mean - background)), noise, clipped)
    rings, profile, summary = _detect(signal, centre, ellipse, mask, noise, prominence, min_width, smoothing)
    notes = []
    if rings["radius_pixels"].size and _leaves_frame(rings["radius_pixels"][0], centre, ellipse, data.shape):
        notes.append("the outermost ring is cut by the image border: its radius comes from the part inside")
    found = _Found(
        **substrate,
        polarity=polarity,
        centre=centre,
        ellipse=ellipse,
        center_source=center_source,
        masked_fraction=float((mask & ~clipped).mean()),
        message="; ".join([summary, *notes]),
        rings=rings,
        profile=profile,
    )
    return _result(found, unit, metres, start)


def _leaves_frame(radius: float, centre, ellipse, shape) -> bool:
    """Whether the ellipse of `radius` (along its major axis) about `centre` reaches past the image's edge."""
    q, angle = ellipse_axes(*ellipse)
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    half_x = radius * math.hypot(c, q * s)  # the bounding box of the ellipse
    half_y = radius * math.hypot(s, q * c)
    x, y = centre
    return x - half_x < -0.5 or y - half_y < -0.5 or x + half_x > shape[1] - 0.5 or y + half_y > shape[0] - 0.5


def _border(image: np.ndarray) -> np.ndarray:
    width = max(2, min(image.shape) // 50)
    return np.concatenate(
        [image[:width].ravel(), image[-width:].ravel(), image[:, :width].ravel(), image[:, -width:].ravel()]
    )


def _pixel_length(pixel_size) -> tuple[str, float]:
    """The unit of the radii ("px" or "m") and the length of a pixel in it."""
    if pixel_size is None:
        return "px", 1.0
    metres = _units.to_si("pixel_size", pixel_size, "length")
    return "m", check_range("pixel_size", metres, 0.0, 1.0, low_open=True)


def _check_centre(center, shape) -> tuple[float, float]:
    """The given centre as two floats inside the image (x in [-0.5, W - 0.5], y in [-0.5, H - 0.5])."""
    try:
        values = np.asarray(center, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"center={center!r} must be two finite numbers (x, y) in pixels") from None
    if isinstance(center, (str, bytes)) or values.size != 2 or not np.isfinite(values).all():
        raise ValueError(f"center={center!r} must be two finite numbers (x, y) in pixels")
    x, y = float(values[0]), float(values[1])
    width, height = shape[1], shape[0]
    if not (-0.5 <= x <= width - 0.5 and -0.5 <= y <= height - 0.5):
        raise ValueError(
            f"center={center!r} is outside the image: x must be in [-0.5, {width - 0.5:g}] and y in"
            f" [-0.5, {height - 0.5:g}] pixels"
        )
    return x, y


def _polarity(mean: np.ndarray, counts: np.ndarray) -> float:
    """+1 when the rings are lighter than their surroundings, -1 when darker (the band-passed profile's skewness)."""
    if mean.size < 16:
        return 1.0
    detail = mean - ndimage.gaussian_filter1d(mean, 8.0 * BINS_PER_PIXEL)
    weights = counts.astype(float)
    detail = detail - float(weights @ detail) / float(weights.sum())
    skew = float(weights @ detail**3)
    return 1.0 if skew >= 0 else -1.0


def _detect(signal, centre, ellipse, mask, noise, prominence: float, min_width: float, smoothing: float):
    """The rings of the radial profile about `centre`: (rings in pixels, profile, a summary)."""
    # imported here: scipy.signal takes ~0.4 s to import
    from scipy.signal import find_peaks

    r, mean, error, counts = _azimuthal_profile(signal, centre, ellipse, mask, noise)
    if r.size < 8:
        raise ValueError(f"center={centre} leaves fewer than 4 pixels of radial profile inside the image")
    smooth = ndimage.gaussian_filter1d(mean, smoothing * BINS_PER_PIXEL) if smoothing > 0 else mean
    smooth_error = error / math.sqrt(max(1.0, 2.0 * math.sqrt(math.pi) * smoothing * BINS_PER_PIXEL))
    # a peak stands out of its base: both are noisy, so the difference has sqrt(2) standard errors
    needed = prominence * math.sqrt(2.0) * smooth_error
    needed[r < 2.0] = np.inf  # the few pixels at the very centre are no ring
    # bases within BASE_WINDOW of the peak: against a far base, the widest swing of the noise looks like a ring
    window = 2 * int(BASE_WINDOW * BINS_PER_PIXEL) + 1
    peaks, props = find_peaks(smooth, prominence=needed, width=min_width * BINS_PER_PIXEL, rel_height=0.5, wlen=window)
    if peaks.size:
        # a ring is also a fair fraction of the strongest: a noise-free image's ripples are not rings
        strong = props["prominences"] >= RELATIVE_PROMINENCE * float(props["prominences"].max())
        peaks = peaks[strong]
        props = {key: value[strong] for key, value in props.items()}
    radii, spread = _ring_centroids(
        r, mean, error, peaks, props["left_ips"], props["right_ips"], props["width_heights"]
    )
    # a peak within two of its widths of the centre is the solid spot there (its edge), not a ring
    ring = radii > 2.0 * props["widths"] / BINS_PER_PIXEL
    peaks, radii, spread = peaks[ring], radii[ring], spread[ring]
    props = {key: value[ring] for key, value in props.items()}
    order = np.argsort(-radii)
    rings = {
        "radius_pixels": radii[order],
        "uncertainty_pixels": np.hypot(spread[order], RADIUS_FLOOR),
        "prominence": props["prominences"][order],
        "width_pixels": props["widths"][order] / BINS_PER_PIXEL,
    }
    if peaks.size:
        summary = f"{peaks.size} rings found, outermost at {radii.max():.1f} px"
    else:
        summary = f"no rings: the radial profile has no peak standing out of its base by {prominence:g} standard errors"
    return rings, (r, mean, error), summary


_RING_KEYS = ("radius_pixels", "uncertainty_pixels", "prominence", "width_pixels")


@dataclasses.dataclass(frozen=True, eq=False)
class _Found:
    """What the image shows, in pixels: the substrate, the centre, the rings and the profile."""

    source: str
    shape: tuple
    background: float
    noise: float
    clipped_fraction: float
    polarity: float  # +1 light deposit on a dark substrate, -1 dark on light
    centre: tuple
    center_source: str
    message: str
    ellipse: tuple = (0.0, 0.0)
    masked_fraction: float = 0.0
    rings: dict = dataclasses.field(default_factory=lambda: {k: np.empty(0) for k in _RING_KEYS})
    profile: tuple | None = None  # (r, mean, standard error) of the azimuthal profile


def _result(found: _Found, unit: str, metres: float, start: float) -> xr.Dataset:
    """The Dataset `rings_from_image` returns, lengths in `unit` (`metres` per pixel)."""
    data_vars, coords = _ring_vars(found.rings, unit, metres, found.noise)
    if found.profile is not None:
        r, mean, error = found.profile
        rdim = ("r",)
        data_vars["profile"] = (
            rdim,
            mean,
            {"units": "1", "long_name": "azimuthal mean of the deposit signal (background subtracted)"},
        )
        data_vars["profile_error"] = (rdim, error, {"units": "1", "long_name": "standard error of the azimuthal mean"})
        coords["profile_radius"] = (rdim, r * metres, {"units": unit, "long_name": "radius of the annulus"})
    attrs = {
        "title": "rings detected in a top-view image of a deposit",
        "multiring_version": package_version("multiring"),
        "source": found.source,
        "image_shape": f"{found.shape[0]} x {found.shape[1]}",
        "units": unit,
        "pixel_size": metres if unit == "m" else math.nan,
        "center_x": float(found.centre[0]),
        "center_y": float(found.centre[1]),
        "center_source": found.center_source,
        "axis_ratio": ellipse_axes(*found.ellipse)[0],
        "major_axis_angle": ellipse_axes(*found.ellipse)[1],
        "tilt_angle": math.degrees(math.acos(ellipse_axes(*found.ellipse)[0])),
        "polarity": "light-on-dark" if found.polarity > 0 else "dark-on-light",
        "background": found.background,
        "noise": found.noise,
        "clipped_fraction": found.clipped_fraction,
        "masked_fraction": found.masked_fraction,
        "ring_count": found.rings["radius_pixels"].size,
        "message": found.message,
        "seconds": time.perf_counter() - start,
    }
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=attrs,
    )


def _ring_vars(rings: dict, unit: str, metres: float, noise: float) -> tuple[dict, dict]:
    """The variables over ``ring`` and its coordinate."""
    ring = ("ring",)
    with np.errstate(divide="ignore", invalid="ignore"):
        cnr = rings["prominence"] / noise if noise > 0 else np.full(rings["prominence"].shape, np.inf)
    data_vars = {
        "radius": (ring, rings["radius_pixels"] * metres, {"units": unit, "long_name": "ring radius"}),
        "radius_uncertainty": (
            ring,
            rings["uncertainty_pixels"] * metres,
            {"units": unit, "long_name": "standard uncertainty of the ring radius"},
        ),
        "radius_pixels": (ring, rings["radius_pixels"], {"units": "px", "long_name": "ring radius in pixels"}),
        "prominence": (
            ring,
            rings["prominence"],
            {"units": "1", "long_name": "how far the ring stands out of the profile (image intensity, 0-1 scale)"},
        ),
        "contrast_to_noise": (
            ring,
            cnr,
            {"units": "1", "long_name": "the ring's prominence over the pixel noise (contrast-to-noise ratio)"},
        ),
        "width": (
            ring,
            rings["width_pixels"] * metres,
            {"units": unit, "long_name": "width of the ring at half its prominence"},
        ),
    }
    coords = {"ring": (ring, np.arange(rings["radius_pixels"].size), {"long_name": "ring, 0 the outermost"})}
    return data_vars, coords
