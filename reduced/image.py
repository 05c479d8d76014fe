"""`rings_from_image`: the ring radii of a dried deposit from a top-view photograph.

The image (an array, or a PNG/TIFF/JPEG file) is reduced to one greyscale channel; the
background level and noise are read off the image border, which also tells whether the
deposit is darker or lighter than the substrate. The deposit's footprint (pixels that
stand out from the background after light smoothing, holes filled) gives the centre when
none is given. The azimuthal mean about the centre is a radial profile with a standard
error per bin (from the spread over each annulus), and the rings are its peaks
(`scipy.signal.find_peaks`, with a prominence of several standard errors and a minimum
width). Each ring's radius is the area-weighted centroid of the peak's upper half: the
peak itself for a sharp ring, the middle of a band for a line that crept while stuck,
which is what `fit_rings` compares with (``ring_position="centroid"``).

An error of the centre by d pixels moves every pixel of a ring by d cos(phi): the
azimuthal mean broadens, but its centroid moves only by ~d^2 / 2r, so radii do not need
a sub-pixel centre.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np
import xarray as xr
from scipy import ndimage

from . import units as _units
from .contract import check_range, package_version

#: rings must stand out of the profile by this many standard errors
DEFAULT_PROMINENCE = 5.0
#: and by this fraction of the profile's range, so that a noise-free image's ripples are not rings
RELATIVE_PROMINENCE = 0.02
#: radial bins per pixel of the azimuthal profile
BINS_PER_PIXEL = 2
#: the uncertainty no ring radius goes below (pixels): the pixel grid's, for a centroid over pixels
RADIUS_FLOOR = 0.2
#: the largest side of the image on which the footprint (and so the centre) is found
FOOTPRINT_SIDE = 512
_LUMA = np.array([0.299, 0.587, 0.114])  # ITU-R BT.601 weights of R, G, B


def load_image(image) -> tuple[np.ndarray, str]:
    """A greyscale float image from an array or a PNG/TIFF/JPEG file, and where it came from."""
    source = "array"
    if isinstance(image, (str, os.PathLike)):
        source = os.fspath(image)
        if not os.path.isfile(source):
            raise ValueError(f"image={source!r} is not a file")
        # imported here: Pillow (installed with matplotlib) is needed only to read a file
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(source) as opened:
                picture = opened.convert("RGB") if opened.mode in ("P", "PA", "CMYK", "YCbCr") else opened.copy()
        except (UnidentifiedImageError, OSError) as exc:
            raise ValueError(f"image={source!r} cannot be read as an image: {exc}") from None
        if picture.mode in ("LA", "RGBA"):
            picture = picture.convert(picture.mode[:-1])  # drop the alpha channel
        image = np.asarray(picture)
    array = np.asarray(image)
    if array.dtype.kind not in "uif":
        raise ValueError(f"image has dtype {array.dtype}; give a numeric array or an image file")
    if array.ndim == 3 and array.shape[2] in (3, 4):
        array = array[..., :3].astype(float) @ _LUMA
    elif array.ndim != 2:
        raise ValueError(f"image has shape {array.shape}; give a 2-D greyscale or an (H, W, 3|4) colour image")
    scale = float(np.iinfo(np.asarray(image).dtype).max) if np.asarray(image).dtype.kind in "ui" else 1.0
    array = np.asarray(array, dtype=float) / scale
    if min(array.shape) < 16:
        raise ValueError(f"image of {array.shape[0]} x {array.shape[1]} pixels is too small (at least 16 x 16)")
    if not np.isfinite(array).all():
        raise ValueError("image has NaN or infinite pixels")
    return array, source


def _border(image: np.ndarray) -> np.ndarray:
    width = max(2, min(image.shape) // 50)
    return np.concatenate(
        [image[:width].ravel(), image[-width:].ravel(), image[:, :width].ravel(), image[:, -width:].ravel()]
    )


def _robust_spread(values: np.ndarray) -> float:
    """Standard deviation from the median absolute deviation (outliers do not count)."""
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def _block_mean(image: np.ndarray, factor: int) -> np.ndarray:
    if factor == 1:
        return image
    h, w = (image.shape[0] // factor) * factor, (image.shape[1] // factor) * factor
    return image[:h, :w].reshape(h // factor, factor, w // factor, factor).mean(axis=(1, 3))


def _footprint(signal: np.ndarray):
    """Centre (x, y), equivalent radius (pixels) and border contact of the deposit, or None."""
    factor = max(1, math.ceil(max(signal.shape) / FOOTPRINT_SIDE))
    small = ndimage.gaussian_filter(_block_mean(signal, factor), 2.0)
    # the smoothed background's own spread sets the threshold (block mean and filter shrink the noise)
    spread = _robust_spread(_border(small))
    threshold = max(5.0 * spread, 1e-3 * float(np.ptp(small)))
    mask = small > threshold
    labels, count = ndimage.label(mask)
    if count == 0:
        return None
    sizes = np.bincount(labels.ravel())[1:]
    largest = int(np.argmax(sizes)) + 1
    if sizes[largest - 1] < 4:
        return None
    disc = ndimage.binary_fill_holes(labels == largest)
    cy, cx = ndimage.center_of_mass(disc)
    touches = bool(disc[0].any() or disc[-1].any() or disc[:, 0].any() or disc[:, -1].any())
    # block (i, j) covers pixels i*f .. i*f + f - 1: its centre is at i*f + (f - 1)/2
    centre = (cx * factor + 0.5 * (factor - 1), cy * factor + 0.5 * (factor - 1))
    radius = math.sqrt(disc.sum() / math.pi) * factor
    return centre, radius, touches


def _azimuthal_profile(signal: np.ndarray, centre) -> tuple:
    """Mean, standard error and pixel count of the signal on annuli of 1/BINS_PER_PIXEL pixel."""
    rows, cols = np.ogrid[: signal.shape[0], : signal.shape[1]]
    radius = np.hypot((cols - centre[0]).astype(np.float32), (rows - centre[1]).astype(np.float32))
    index = (radius * BINS_PER_PIXEL).astype(np.intp).ravel()
    values = signal.ravel()
    counts = np.bincount(index)
    sums = np.bincount(index, weights=values)
    squares = np.bincount(index, weights=values * values)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = sums / counts
        variance = np.maximum(squares / counts - mean**2, 0.0) * counts / np.maximum(counts - 1, 1)
        error = np.sqrt(variance / counts)
    r = (np.arange(counts.size) + 0.5) / BINS_PER_PIXEL
    # keep annuli that lie mostly inside the image (a full annulus has 2 pi r / bins pixels)
    full = 2.0 * math.pi * r / BINS_PER_PIXEL
    keep = (counts >= 3) & (counts >= 0.5 * full)
    last = int(np.flatnonzero(keep)[-1]) + 1 if keep.any() else 0
    r, mean, error, counts = r[:last], mean[:last], error[:last], counts[:last]
    # near the centre an annulus can miss every pixel centre: interpolate it, with no weight
    empty = counts < 2
    if empty.any() and (~empty).any():
        mean[empty] = np.interp(r[empty], r[~empty], mean[~empty])
        error[empty] = np.inf
    return r, mean, error, counts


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
    prominence: float = DEFAULT_PROMINENCE,
    min_width: float = 1.0,
    smoothing: float = 0.5,
) -> xr.Dataset:
    """Detect the rings of a dried deposit in a top-view image.

    Parameters
    ----------
    image : array_like, str or path
        A greyscale (H, W) or colour (H, W, 3|4) array, or a PNG/TIFF/JPEG file. Rings
        darker than the substrate and rings lighter than it both work.
    pixel_size : float or str, optional
        The length of one pixel: metres, or a quantity such as "2um". Without it, radii
        are in pixels.
    center : (x, y), optional
        The deposit's centre in pixels (x the column, y the row, from the top-left pixel's
        centre); found from the deposit's footprint when not given.
    prominence : float
        How far a ring must stand out of the radial profile, in standard errors of the
        profile (and at least 2 % of its range).
    min_width : float
        Smallest width of a ring at half its prominence (pixels).
    smoothing : float
        Gaussian smoothing of the profile before the peak search (pixels; 0: none).

    Returns
    -------
    xarray.Dataset
        Over ``ring`` (outermost first): ``radius``, ``radius_uncertainty`` (standard
        error from the profile's noise, at least 0.2 pixel), ``radius_pixels``,
        ``prominence``, ``width``; over ``r``: the azimuthal ``profile`` (background
        subtracted, deposit positive) and ``profile_error``. Attributes: ``center_x``,
        ``center_y``, ``center_source``, ``polarity``, ``footprint_radius``,
        ``ring_count``, ``message`` (what was found, or why nothing was), ``seconds``.
    """
    start = time.perf_counter()
    data, source = load_image(image)
    unit, metres = _pixel_length(pixel_size)
    prominence = check_range("prominence", prominence, 0.0, low_open=True)
    min_width = check_range("min_width", min_width, 0.0)
    smoothing = check_range("smoothing", smoothing, 0.0)
    given = None if center is None else _check_centre(center)

    background, noise, polarity, signal = _substrate(data)
    substrate = {"source": source, "shape": data.shape, "background": background, "noise": noise, "polarity": polarity}
    located = _locate(signal, given)
    if located is None:
        message = "no rings: no deposit stands out of the background (the image is uniform within its noise)"
        found = _Found(**substrate, centre=(math.nan, math.nan), center_source="not found", message=message)
        return _result(found, unit, metres, start)
    centre, center_source, footprint_radius, notes = located
    rings, profile, summary = _detect(signal, centre, prominence, min_width, smoothing)
    found = _Found(
        **substrate,
        centre=centre,
        center_source=center_source,
        message="; ".join([summary, *notes]),
        rings=rings,
        profile=profile,
        footprint_radius=footprint_radius,
    )
    return _result(found, unit, metres, start)


def _pixel_length(pixel_size) -> tuple[str, float]:
    """The unit of the radii ("px" or "m") and the length of a pixel in it."""
    if pixel_size is None:
        return "px", 1.0
    metres = _units.to_si("pixel_size", pixel_size, "length")
    return "m", check_range("pixel_size", metres, 0.0, low_open=True)


def _check_centre(center) -> tuple[float, float]:
    centre = tuple(float(v) for v in np.asarray(center, dtype=float).ravel())
    if len(centre) != 2 or not all(math.isfinite(v) for v in centre):
        raise ValueError(f"center={center!r} must be two finite numbers (x, y) in pixels")
    return centre


def _substrate(data: np.ndarray) -> tuple[float, float, float, np.ndarray]:
    """Background level and noise (from the border), polarity, and the deposit signal (positive)."""
    border = _border(data)
    background = float(np.median(border))
    noise = _robust_spread(border)
    # which way the deposit goes: the larger excursion from the background, light or dark
    sample = data[:: max(1, data.shape[0] // 512), :: max(1, data.shape[1] // 512)] - background
    high, low = np.percentile(sample, [99.5, 0.5])
    polarity = 1.0 if high >= -low else -1.0
    return background, noise, polarity, polarity * (data - background)


def _locate(signal: np.ndarray, given):
    """(centre, its source, footprint radius, notes), or None when no centre is given and no deposit found."""
    footprint = _footprint(signal)
    if given is not None:
        return given, "given", math.nan if footprint is None else footprint[1], []
    if footprint is None:
        return None
    centre, radius, touches = footprint
    notes = ["the deposit touches the image border: its centre (and so the radii) may be biased"] if touches else []
    return centre, "found: centroid of the deposit's footprint", radius, notes


def _detect(signal: np.ndarray, centre, prominence: float, min_width: float, smoothing: float):
    """The rings of the radial profile about `centre`: (rings in pixels, profile, a summary)."""
    # imported here: scipy.signal takes ~0.4 s to import
    from scipy.signal import find_peaks

    r, mean, error, counts = _azimuthal_profile(signal, centre)
    if r.size < 8:
        raise ValueError(f"center={centre} leaves fewer than 4 pixels of radial profile inside the image")
    smooth = ndimage.gaussian_filter1d(mean, smoothing * BINS_PER_PIXEL) if smoothing > 0 else mean
    smooth_error = error / math.sqrt(max(1.0, 2.0 * math.sqrt(math.pi) * smoothing * BINS_PER_PIXEL))
    outer = r >= 2.0
    needed = np.maximum(prominence * smooth_error, RELATIVE_PROMINENCE * float(np.ptp(smooth[outer])))
    needed[r < 2.0] = np.inf  # the few pixels at the very centre are no ring
    peaks, props = find_peaks(smooth, prominence=needed, width=min_width * BINS_PER_PIXEL, rel_height=0.5)
    radii, spread = _ring_centroids(
        r, mean, error, peaks, props["left_ips"], props["right_ips"], props["width_heights"]
    )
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
        summary = (
            f"no rings: the radial profile has no peak standing out by {prominence:g} standard errors"
            f" and {100 * RELATIVE_PROMINENCE:g} % of its range"
        )
    return rings, (r, mean, error), summary


_RING_KEYS = ("radius_pixels", "uncertainty_pixels", "prominence", "width_pixels")


@dataclasses.dataclass(frozen=True, eq=False)
class _Found:
    """What the image shows, in pixels: the substrate, the centre, the rings and the profile."""

    source: str
    shape: tuple
    background: float
    noise: float
    polarity: float  # +1 light deposit on a dark substrate, -1 dark on light
    centre: tuple
    center_source: str
    message: str
    rings: dict = dataclasses.field(default_factory=lambda: {k: np.empty(0) for k in _RING_KEYS})
    profile: tuple | None = None  # (r, mean, standard error) of the azimuthal profile
    footprint_radius: float = math.nan


def _result(found: _Found, unit: str, metres: float, start: float) -> xr.Dataset:
    """The Dataset `rings_from_image` returns, lengths in `unit` (`metres` per pixel)."""
    data_vars, coords = _ring_vars(found.rings, unit, metres)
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
        "polarity": "light-on-dark" if found.polarity > 0 else "dark-on-light",
        "background": found.background,
        "noise": found.noise,
        "footprint_radius": found.footprint_radius * metres,
        "ring_count": found.rings["radius_pixels"].size,
        "message": found.message,
        "seconds": time.perf_counter() - start,
    }
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=attrs,
    )


def _ring_vars(rings: dict, unit: str, metres: float) -> tuple[dict, dict]:
    """The variables over ``ring`` and its coordinate."""
    ring = ("ring",)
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
        "width": (
            ring,
            rings["width_pixels"] * metres,
            {"units": unit, "long_name": "width of the ring at half its prominence"},
        ),
    }
    coords = {"ring": (ring, np.arange(rings["radius_pixels"].size), {"long_name": "ring, 0 the outermost"})}
    return data_vars, coords
