"""Reading a photograph of a deposit: one greyscale float image, its clipped pixels, its size checked first.

Files are read by maintained readers: TIFF by tifffile (8-, 16- and 32-bit, greyscale or
RGB, the formats microscope cameras write), everything else (PNG, JPEG, BMP, ...) by
Pillow. The image's size is read from the header and checked against `MAX_PIXELS` and
the memory available before a pixel is decoded, so that a huge file (or a decompression
bomb) is refused with the limit and how to raise it instead of exhausting the memory.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

#: the largest image read (pixels); a camera's frame has 1e6-6e7. Raise it for larger trusted images.
MAX_PIXELS = 100_000_000
#: the longest side at most this many times the shortest
MAX_ASPECT = 10
#: working memory of `rings_from_image` per pixel (bytes): the float image, radii, bin indices, masks
BYTES_PER_PIXEL = 48
_LUMA = np.array([0.299, 0.587, 0.114])  # ITU-R BT.601 weights of R, G, B
_TIFF_SUFFIXES = (".tif", ".tiff")


def available_memory() -> float:
    """Bytes of memory the system can give now (MemAvailable on Linux), or inf when unknown."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def check_size(height: int, width: int, source: str) -> None:
    """Refuse an image too large for `MAX_PIXELS` or for the memory available."""
    pixels = int(height) * int(width)
    name = f"image={source!r}" if source != "array" else "image"
    if pixels > MAX_PIXELS:
        raise ValueError(
            f"{name} has {height} x {width} = {pixels:,} pixels, more than the limit of {MAX_PIXELS:,}"
            " (reduced.image_read.MAX_PIXELS: raise it for a larger trusted image, or bin the image down)"
        )
    needed, free = pixels * BYTES_PER_PIXEL, available_memory()
    if needed > free:
        raise ValueError(
            f"{name} has {height} x {width} pixels, which need about {needed / 2**30:.1f} GiB of memory;"
            f" {free / 2**30:.1f} GiB are available (bin the image down or free memory)"
        )


def read_file(source: str) -> np.ndarray:
    """The pixels of an image file as an array (integer or float, greyscale or colour)."""
    if not os.path.isfile(source):
        raise ValueError(f"image={source!r} is not a file")
    if os.path.getsize(source) == 0:
        raise ValueError(f"image={source!r} is an empty file")
    if source.lower().endswith(_TIFF_SUFFIXES):
        return _read_tiff(source)
    return _read_pillow(source)


def _read_tiff(source: str) -> np.ndarray:
    import tifffile  # imported here: only a TIFF needs it

    try:
        with tifffile.TiffFile(source) as tif:
            page = tif.pages[0]
            shape = page.shape
            check_size(shape[0], shape[1] if len(shape) > 1 else 1, source)
            return page.asarray()
    except (tifffile.TiffFileError, OSError, ValueError, IndexError) as exc:
        if isinstance(exc, ValueError) and str(exc).startswith("image="):
            raise
        raise ValueError(f"image={source!r} cannot be read as a TIFF image: {exc}") from None


def _read_pillow(source: str) -> np.ndarray:
    # imported here: Pillow (installed with matplotlib) is needed only to read a file
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            # Pillow warns above its own pixel limit; ours (check_size) decides
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(source) as opened:
                check_size(opened.size[1], opened.size[0], source)
                picture = _greyscale_or_rgb(opened)
    except Image.DecompressionBombError:
        limit = 2 * (Image.MAX_IMAGE_PIXELS or 0)
        raise ValueError(
            f"image={source!r} has more than {limit:,} pixels, the limit of Pillow's guard against decompression"
            " bombs (2 x PIL.Image.MAX_IMAGE_PIXELS): for a trusted file raise PIL.Image.MAX_IMAGE_PIXELS"
            " (and reduced.image_read.MAX_PIXELS), or bin the image down"
        ) from None
    except (UnidentifiedImageError, OSError, SyntaxError) as exc:
        raise ValueError(f"image={source!r} cannot be read as an image: {exc}") from None
    return picture


def _greyscale_or_rgb(opened) -> np.ndarray:
    """The decoded pixels: 1-bit read as 0/1, palettes and other colour spaces as RGB, alpha dropped."""
    mode = opened.mode
    if mode == "1":
        return np.asarray(opened.convert("L")) // 255  # a 1-bit image: 0 and 1
    if mode in ("P", "PA", "CMYK", "YCbCr", "LAB", "HSV"):
        return np.asarray(opened.convert("RGB"))
    if mode in ("LA", "RGBA", "La", "RGBa"):
        return np.asarray(opened.convert(mode[0] if mode.startswith("L") else "RGB"))
    array = np.asarray(opened)
    if mode == "I" and array.size and 0 <= int(array.min()) and int(array.max()) <= 65535:
        return array.astype(np.uint16)  # a 16-bit image Pillow holds as 32-bit integers
    return array


def to_grey(image, source: str) -> tuple[np.ndarray, float]:
    """A 2-D float image on the 0-1 scale of its type (integers by their maximum), and that scale."""
    array = np.asarray(image)
    if array.dtype.kind not in "buif":
        raise ValueError(f"image has dtype {array.dtype}; give a numeric array or an image file")
    if array.ndim == 3 and array.shape[2] in (3, 4):
        height, width = array.shape[:2]
    elif array.ndim == 2:
        height, width = array.shape
    else:
        raise ValueError(f"image has shape {array.shape}; give a 2-D greyscale or an (H, W, 3|4) colour image")
    if min(height, width) < 16:
        raise ValueError(f"image of {height} x {width} pixels is too small (at least 16 x 16)")
    if max(height, width) > MAX_ASPECT * min(height, width):
        raise ValueError(
            f"image of {height} x {width} pixels is more than {MAX_ASPECT} times as long as it is wide; a deposit's"
            " rings need a frame closer to square: crop the image around the deposit"
        )
    check_size(height, width, source)
    if array.dtype.kind == "b":
        scale = 1.0
    elif array.dtype.kind in "ui":
        scale = float(np.iinfo(array.dtype).max)
    else:
        scale = 1.0
    if array.ndim == 3:
        grey = array[..., :3].astype(float) @ _LUMA
    else:
        grey = array.astype(float)
    if not np.isfinite(grey).all():
        raise ValueError("image has NaN or infinite pixels")
    if scale != 1.0:
        grey /= scale
    return grey, scale


def load_image(image) -> tuple[np.ndarray, str]:
    """A greyscale float image (0-1 scale of its type) from an array or an image file, and where it came from."""
    source = "array"
    if isinstance(image, (str, bytes)) or hasattr(image, "__fspath__"):
        source = os.fsdecode(image)
        image = read_file(source)
    grey, _ = to_grey(image, source)
    return grey, source
