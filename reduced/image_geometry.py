"""Where the rings of a photograph are centred, and how the camera's tilt squeezes them.

The centre and the ellipse come from the rings themselves, not from a threshold of the
frame (which a clipped background, uneven illumination, dust or a scale bar would fool):

1. The image is band-passed (a difference of Gaussians, 1 and 8 pixels of a copy binned
   to at most `GEOMETRY_SIDE` pixels): a smooth illumination gradient or vignetting goes,
   the rings' edges stay. Clipped pixels carry no information and are left out.
2. A first centre is the radial-symmetry centre (Parthasarathy, Nature Methods 9, 724
   (2012)): the point closest, in the least-squares sense, to the lines along the
   band-passed image's strongest gradients. Every ring's edge points at its centre; the
   fit is iteratively reweighted (Cauchy weights) so that the edges of dust specks, a scale
   bar or the frame, which point elsewhere, do not pull it.
3. The centre and the ellipse (axis ratio q and the major axis' direction, as the two
   components e = (1 - q)(cos 2 phi, sin 2 phi), smooth through a circle) are then those
   that make the azimuthal profile sharpest: the between-annulus sum of squares of the
   band-passed image, with linear (soft) binning so that it is smooth in the geometry,
   maximised by Nelder-Mead. A ring is sharpest in the profile when the annuli follow it.

A circle of radius R seen by a camera tilted by t is an ellipse with semi-axes R and
R cos t: the major semi-axis is the true radius, so radii are measured along it
(`elliptic_radius`), and q = cos t.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage, optimize

#: the largest side of the binned copy on which the geometry is found (pixels)
GEOMETRY_SIDE = 400
#: the band-pass of the geometry (binned pixels): a difference of Gaussians
BAND_PASS = (1.0, 8.0)
#: the smallest axis ratio searched (a camera tilted by 37 degrees)
MIN_AXIS_RATIO = 0.8


def block_mean(image: np.ndarray, factor: int) -> np.ndarray:
    """Mean over factor x factor blocks (the edge rows and columns that do not fill one are dropped)."""
    if factor == 1:
        return image
    h, w = (image.shape[0] // factor) * factor, (image.shape[1] // factor) * factor
    return image[:h, :w].reshape(h // factor, factor, w // factor, factor).mean(axis=(1, 3))


def binning_factor(shape, side: int = GEOMETRY_SIDE) -> int:
    """The block size that brings the longer side to at most `side`, keeping the shorter at least 16."""
    return max(1, min(math.ceil(max(shape) / side), min(shape) // 16))


def clipped_mask(image: np.ndarray) -> np.ndarray:
    """Pixels at the image's lowest or highest value when many hold it (a clipped exposure)."""
    mask = np.zeros(image.shape, dtype=bool)
    for value in (float(image.min()), float(image.max())):
        at = image == value
        if at.sum() > 1e-3 * image.size:
            mask |= at
    if mask.all():
        mask[:] = False  # a constant image: nothing is clipped, there is nothing at all
    return mask


def pixel_noise(image: np.ndarray, clipped: np.ndarray) -> float:
    """Standard deviation of the pixel noise from differences of neighbours, unclipped pairs only.

    The median absolute difference of horizontal and vertical neighbours, / (0.6745 sqrt 2):
    smooth illumination and ring edges (a few pixels of each annulus) do not move the median,
    and pixels clipped flat (which would read as no noise at all) are left out.
    """
    step = max(1, round(math.sqrt(image.size / 1e6)))  # about 1e6 pixels, 2e6 differences
    sample, flat = image[::step, ::step], clipped[::step, ::step]
    parts = []
    for axis in (0, 1):
        diff = np.diff(sample, axis=axis)
        keep = ~(np.delete(flat, 0, axis=axis) | np.delete(flat, -1, axis=axis))
        parts.append(diff[keep])
    differences = np.concatenate(parts)
    if differences.size < 16:
        return 0.0
    return float(np.median(np.abs(differences))) / (0.6745 * math.sqrt(2.0))


def band_pass(image: np.ndarray, clipped: np.ndarray) -> np.ndarray:
    """The difference of Gaussians of the image (clipped pixels 0), extremes clipped at 0.2/99.8 %."""
    filled = np.where(clipped, np.median(image[~clipped]) if (~clipped).any() else 0.0, image)
    fine, coarse = BAND_PASS
    result = ndimage.gaussian_filter(filled, fine) - ndimage.gaussian_filter(filled, coarse)
    result[ndimage.binary_dilation(clipped, iterations=2)] = 0.0
    low, high = np.percentile(result, [0.2, 99.8])
    return np.clip(result, low, high)


def radial_symmetry_centre(band: np.ndarray) -> tuple[float, float] | None:
    """(x, y) nearest to the lines along the strongest gradients, Cauchy-reweighted; None without any."""
    gy, gx = np.gradient(ndimage.gaussian_filter(band, 1.0))
    magnitude = np.hypot(gx, gy)
    edge = 4
    magnitude[:edge], magnitude[-edge:], magnitude[:, :edge], magnitude[:, -edge:] = 0, 0, 0, 0
    threshold = np.percentile(magnitude, 95.0)
    if not threshold > 0:
        return None
    rows, cols = np.nonzero(magnitude > threshold)
    if rows.size < 20:
        return None
    # each line passes through its pixel along the gradient; t is the unit normal to the line
    n = magnitude[rows, cols]
    tx, ty = -gy[rows, cols] / n, gx[rows, cols] / n
    px, py = cols.astype(float), rows.astype(float)
    weight = n**2
    centre = np.array([band.shape[1] / 2.0, band.shape[0] / 2.0])
    for _ in range(20):
        a = np.array(
            [[np.sum(weight * tx * tx), np.sum(weight * tx * ty)], [np.sum(weight * tx * ty), np.sum(weight * ty * ty)]]
        )
        b = np.array([np.sum(weight * tx * (tx * px + ty * py)), np.sum(weight * ty * (tx * px + ty * py))])
        if abs(np.linalg.det(a)) <= 1e-12 * np.trace(a) ** 2:
            return None  # the lines are (nearly) parallel: no centre
        new = np.linalg.solve(a, b)
        distance = np.abs(tx * (new[0] - px) + ty * (new[1] - py))
        scale = max(1.4826 * float(np.median(distance)), 0.5)
        weight = n**2 / (1.0 + (distance / (2.385 * scale)) ** 2)  # Cauchy
        converged = np.hypot(*(new - centre)) < 1e-3
        centre = new
        if converged:
            break
    return float(centre[0]), float(centre[1])


def elliptic_radius(dx, dy, e1: float, e2: float):
    """The radius along the major axis of the ellipse through (dx, dy) (see the module docstring)."""
    e = math.hypot(e1, e2)
    if e == 0.0:
        return np.hypot(dx, dy)
    q = 1.0 - e
    cos2, sin2 = e1 / e, e2 / e
    # M = R diag(1, 1/q^2) R^T with R the rotation by phi; cos 2phi and sin 2phi give its entries
    mean, half = 0.5 * (1.0 + q**-2), 0.5 * (1.0 - q**-2)
    a, b, c = mean + half * cos2, half * sin2, mean - half * cos2
    return np.sqrt(np.maximum(a * dx * dx + 2.0 * b * dx * dy + c * dy * dy, 0.0))


def _sharpness(band: np.ndarray, weight: np.ndarray, rows, cols, r_max: float):
    """The objective: minus the between-annulus sum of squares over the geometry (x, y, e1, e2)."""
    values = band.ravel()

    def objective(p):
        x, y, e1, e2 = p
        if math.hypot(e1, e2) > 1.0 - MIN_AXIS_RATIO:
            return math.inf
        r = elliptic_radius(cols - np.float32(x), rows - np.float32(y), e1, e2).ravel()
        inside = r < r_max
        r, v, w = r[inside], values[inside], weight.ravel()[inside]
        low = r.astype(np.intp)
        frac = r - low
        size = int(r_max) + 2
        sums = np.bincount(low, w * v * (1.0 - frac), size) + np.bincount(low + 1, w * v * frac, size)
        counts = np.bincount(low, w * (1.0 - frac), size) + np.bincount(low + 1, w * frac, size)
        ok = counts > 0
        return -float(np.sum(sums[ok] ** 2 / counts[ok]))

    return objective


def find_geometry(image: np.ndarray, clipped: np.ndarray, given=None, tilt: bool = True):
    """The centre (x, y, pixels of `image`), the ellipse (e1, e2) and how it was found; or None.

    `given` is a centre to hold (then only the ellipse is fitted); `tilt` False fits a circle.
    """
    factor = binning_factor(image.shape)
    small = block_mean(image, factor)
    small_clipped = block_mean(clipped.astype(float), factor) > 0.5
    if (~small_clipped).sum() < 64 or float(np.ptp(small[~small_clipped])) == 0.0:
        return None
    band = band_pass(small, small_clipped)

    def to_small(v):
        return (v - 0.5 * (factor - 1)) / factor

    if given is None:
        start = radial_symmetry_centre(band)
        if start is None:
            return None
        source = "found: the rings' radial-symmetry centre, refined by the sharpest azimuthal profile"
    else:
        start = (to_small(given[0]), to_small(given[1]))
        source = "given"
    rows, cols = np.ogrid[: band.shape[0], : band.shape[1]]
    rows, cols = rows.astype(np.float32), cols.astype(np.float32)
    weight = (~small_clipped).astype(float)
    corners = np.array([[0, 0], [0, band.shape[0]], [band.shape[1], 0], [band.shape[1], band.shape[0]]])
    r_max = float(np.max(np.hypot(corners[:, 0] - start[0], corners[:, 1] - start[1]))) + 2.0
    raw = _sharpness(band, weight, rows, cols, r_max)
    scale = abs(raw(np.array([start[0], start[1], 0.0, 0.0]))) or 1.0

    def objective(p):
        return raw(p) / scale  # near -1: the tolerance below is relative

    if given is None:
        steps = [2.0, 2.0] + ([0.02, 0.02] if tilt else [])

        def full(p):
            return objective(np.concatenate([p, np.zeros(4 - p.size)]))

        x0 = np.array([start[0], start[1], 0.0, 0.0][: len(steps)])
        simplex = np.vstack([x0] + [x0 + np.eye(len(steps))[k] * steps[k] for k in range(len(steps))])
        best = optimize.minimize(
            full,
            x0,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "xatol": 0.05, "fatol": 1e-7, "maxfev": 600},
        ).x
        best = np.concatenate([best, np.zeros(4 - best.size)])
    elif tilt:
        simplex = np.array([[0.0, 0.0], [0.02, 0.0], [0.0, 0.02]])
        e = optimize.minimize(
            lambda p: objective(np.array([start[0], start[1], p[0], p[1]])),
            np.zeros(2),
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "xatol": 2e-4, "fatol": 1e-7, "maxfev": 300},
        ).x
        best = np.array([start[0], start[1], e[0], e[1]])
    else:
        best = np.array([start[0], start[1], 0.0, 0.0])
    x, y = (
        given if given is not None else (best[0] * factor + 0.5 * (factor - 1), best[1] * factor + 0.5 * (factor - 1))
    )
    return (float(x), float(y)), (float(best[2]), float(best[3])), source


def ellipse_axes(e1: float, e2: float) -> tuple[float, float]:
    """(axis ratio q = minor / major, direction of the major axis in degrees from the x axis, in [0, 180))."""
    e = math.hypot(e1, e2)
    if e == 0.0:
        return 1.0, 0.0
    return 1.0 - e, math.degrees(0.5 * math.atan2(e2, e1)) % 180.0
