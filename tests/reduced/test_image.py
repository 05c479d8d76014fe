"""rings_from_image: ring radii from a top view of a deposit, checked on rendered photographs.

The images are rendered from the model's own deposit profile
(`comparisons.fit_methods.synthetic_deposit_image`: blur, saturating optical density, pixel
integration, noise, an off-centre drop, and the effects of a real camera: clipping, uneven
illumination, tilt, dust, a scale bar, file formats), so the true radii are the model's.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reduced
from comparisons import fit_methods
from comparisons.fit_methods import synthetic_deposit_image
from reduced import Scene, fit_rings, rings_from_image
from reduced.image import _azimuthal_profile
from reduced.image_geometry import clipped_mask, pixel_noise

PINNED = Scene(theta_0=0.4, theta_e=0.4, theta_r=0.2, k_ev=1e-3, C=10.0, alpha=math.inf)
R0_PIXELS = 200.0
CENTRE = (270.4, 241.7)


@pytest.fixture(scope="module")
def truth():
    return reduced.ring_table(reduced.simulate(PINNED))["radius_pin"].values * R0_PIXELS


@pytest.fixture(scope="module")
def light_on_dark():
    return synthetic_deposit_image(PINNED, pixels=512, radius_pixels=R0_PIXELS, center=CENTRE, seed=1)


def test_rings_of_a_blurred_noisy_off_centre_image_within_a_pixel(light_on_dark, truth):
    found = rings_from_image(light_on_dark)
    assert found.attrs["polarity"] == "light-on-dark"
    assert found.attrs["center_source"].startswith("found")
    assert math.hypot(found.attrs["center_x"] - CENTRE[0], found.attrs["center_y"] - CENTRE[1]) < 1.0
    radii = found["radius"].values
    # every ring down to 11 px (blur 1.5 px); the innermost, 4 px inside it, merges with the solid circle
    assert radii.size == truth.size - 1
    np.testing.assert_array_less(np.abs(radii - truth[: radii.size]), 1.0)
    assert (found["radius_uncertainty"].values >= 0.2).all()
    assert found["radius"].attrs["units"] == "px"
    # and the drop follows from them: the truth lies in the intervals
    fit = fit_rings(found, theta_e=0.4, alpha="pinned", R0=R0_PIXELS)
    for name, value in (("theta_r", 0.2), ("c_k_ev", 0.01)):
        low, high = fit["lower"].sel(parameter=name).item(), fit["upper"].sel(parameter=name).item()
        assert low <= value <= high, (name, low, high)
        assert high - low < 0.1 * value  # and they are informative: seven rings to a fifth of a pixel
    assert fit.attrs["goodness_of_fit_p"] > 1e-3


def test_dark_rings_on_a_light_substrate_and_a_given_centre(truth):
    image = synthetic_deposit_image(
        PINNED, pixels=512, radius_pixels=R0_PIXELS, center=CENTRE, dark_rings=True, noise=0.03, seed=2
    )
    found = rings_from_image(image)
    assert found.attrs["polarity"] == "dark-on-light"
    np.testing.assert_array_less(np.abs(found["radius"].values - truth[: found.sizes["ring"]]), 1.0)
    given = rings_from_image(image, center=CENTRE)
    assert given.attrs["center_source"] == "given"
    np.testing.assert_allclose(given["radius"].values, found["radius"].values, atol=0.1)


def test_pixel_size_gives_lengths(light_on_dark):
    found = rings_from_image(light_on_dark, pixel_size="2um")
    assert found["radius"].attrs["units"] == "m"
    np.testing.assert_allclose(found["radius"].values, 2e-6 * found["radius_pixels"].values)
    assert found["radius"].values[0] == pytest.approx(R0_PIXELS * 2e-6, abs=2e-6)
    assert rings_from_image(light_on_dark, pixel_size=2e-6)["radius"].values[0] == found["radius"].values[0]


@pytest.mark.parametrize("suffix", ["png", "tif", "jpg"])
def test_image_files_and_colour(light_on_dark, tmp_path, suffix):
    from PIL import Image

    reference = rings_from_image(light_on_dark)["radius"].values
    grey = (light_on_dark * 255).round().astype(np.uint8)
    colour = np.stack([grey, grey, grey], axis=-1)  # a colour photograph of a grey deposit
    path = tmp_path / f"deposit.{suffix}"
    Image.fromarray(colour if suffix == "jpg" else grey).save(path, **({"quality": 95} if suffix == "jpg" else {}))
    found = rings_from_image(path)
    assert found.attrs["source"] == str(path)
    np.testing.assert_allclose(found["radius"].values, reference, atol=0.3)
    np.testing.assert_allclose(rings_from_image(colour)["radius"].values, reference, atol=0.1)


def test_an_image_without_rings_says_so():
    rng = np.random.default_rng(0)
    blank = 0.5 + rng.normal(0.0, 0.02, (300, 300))
    found = rings_from_image(blank)
    assert found.sizes["ring"] == 0 and found.attrs["ring_count"] == 0
    assert found.attrs["message"].startswith("no rings")
    # a uniform disc (a mountain-like deposit) stands out but has no ring
    y, x = np.mgrid[:300, :300]
    disc = np.where(np.hypot(x - 140.0, y - 160.0) < 100.0, 0.3, 0.8) + rng.normal(0.0, 0.02, (300, 300))
    found = rings_from_image(disc)
    assert found.sizes["ring"] == 0
    assert found.attrs["message"].startswith("no rings: the radial profile has no peak")
    assert math.hypot(found.attrs["center_x"] - 140.0, found.attrs["center_y"] - 160.0) < 1.0
    with pytest.raises(ValueError, match="at least 2"):
        fit_rings(found, theta_e=0.4)


@pytest.mark.parametrize(
    ("image", "kwargs", "match"),
    [
        (np.zeros(100), {}, "shape"),
        (np.zeros((8, 8)), {}, "too small"),
        (np.full((50, 50), np.nan), {}, "NaN"),
        ("no-such-file.png", {}, "is not a file"),
        (np.zeros((50, 50)), {"pixel_size": "2 kg"}, "pixel_size"),
        (np.zeros((50, 50)), {"center": (1.0,)}, "center"),
    ],
)
def test_bad_images_are_refused(image, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rings_from_image(image, **kwargs)


def test_the_azimuthal_profile_of_the_radius_is_the_radius():
    # an image whose value is the distance from the centre: each annulus (half a pixel wide)
    # averages pixels from inside it, so its mean is its midpoint to a small fraction of the
    # half-bin (0.25 px); measured 0.024 px at most beyond 20 px. A constant has no spread.
    centre = (117.3, 96.8)
    rows, cols = np.mgrid[:200, :240]
    r, mean, error, counts = _azimuthal_profile(np.hypot(cols - centre[0], rows - centre[1]), centre)
    outer = r > 20.0
    np.testing.assert_array_less(np.abs(mean[outer] - r[outer]), 0.05)
    r, mean, error, counts = _azimuthal_profile(np.full((200, 240), 0.4), centre)
    np.testing.assert_allclose(mean, 0.4, rtol=1e-12)
    np.testing.assert_array_less(error[np.isfinite(error)], 1e-6)


def test_the_noise_survives_a_clipped_background():
    # a dark disc on a background clipped at white (0.02 noise about 1.05): the border is flat at 1.0,
    # so its spread says 0; neighbour differences of unclipped pixels give the noise back
    rng = np.random.default_rng(3)
    y, x = np.mgrid[:300, :300]
    level = np.where(np.hypot(x - 150.0, y - 150.0) < 100.0, 0.5, 1.05)
    image = np.clip(level + rng.normal(0.0, 0.02, level.shape), 0.0, 1.0)
    clipped = clipped_mask(image)
    assert clipped.mean() > 0.4 and not clipped[150, 150]
    assert pixel_noise(image, clipped) == pytest.approx(0.02, rel=0.05)
    border = np.concatenate([image[:5].ravel(), image[-5:].ravel()])
    assert 1.4826 * np.median(np.abs(border - np.median(border))) < 0.005  # what the border said


def test_the_clipped_photograph_that_fooled_the_footprint():
    # 1024 x 1024, dark rings on a substrate overexposed past white (clipped), noise 0.02, centre
    # (530.3, 497.8): a threshold of the frame took the whole image as the deposit (centre at
    # 511.5, 511.5, radii off by up to 21.7 px); the rings' own symmetry finds it
    centre = (530.3, 497.8)
    image = synthetic_deposit_image(
        PINNED, pixels=1024, radius_pixels=400.0, center=centre, dark_rings=True, substrate=1.05, contrast=0.6,
        supersample=2, seed=5,
    )  # fmt: skip
    assert (image == 1.0).mean() > 0.3
    found = rings_from_image(image)
    assert math.hypot(found.attrs["center_x"] - centre[0], found.attrs["center_y"] - centre[1]) < 0.5
    truth = reduced.ring_table(reduced.simulate(PINNED))["radius_pin"].values * 400.0
    radii = found["radius"].values
    assert radii.size >= 6
    np.testing.assert_array_less(np.abs(radii - truth[: radii.size]), 1.0)
    assert found.attrs["polarity"] == "dark-on-light" and found.attrs["clipped_fraction"] > 0.3


def test_a_tilted_camera_is_found_reported_and_corrected():
    image = synthetic_deposit_image(
        PINNED, pixels=512, radius_pixels=R0_PIXELS, center=CENTRE, axis_ratio=0.95, axis_angle=120.0, seed=4
    )
    found = rings_from_image(image)
    assert found.attrs["axis_ratio"] == pytest.approx(0.95, abs=2e-3)
    assert found.attrs["major_axis_angle"] == pytest.approx(120.0, abs=2.0)
    assert found.attrs["tilt_angle"] == pytest.approx(math.degrees(math.acos(0.95)), abs=0.5)
    truth = reduced.ring_table(reduced.simulate(PINNED))["radius_pin"].values * R0_PIXELS
    np.testing.assert_array_less(np.abs(found["radius"].values - truth[: found.sizes["ring"]]), 1.0)
    # as circles, the outermost ring (10 px narrower across than along) is smeared off by more
    circles = rings_from_image(image, tilt=False)
    assert circles.attrs["axis_ratio"] == 1.0
    assert abs(circles["radius"].values[0] - truth[0]) > 2.0


@pytest.mark.parametrize(
    "effect",
    [
        "illumination gradient, 3x the ring contrast",
        "off-centre, cut by the frame",
        "all at once (clipped, vignetting, tilt, cut, dust, bar, JPEG)",
    ],
)
def test_photographs_meet_the_goals(effect, tmp_path):
    # centre within 2 px, every ring of CNR >= 5 within 1 px, weaker rings within 2 stated
    # uncertainties or not reported, no spurious ring (the README table's rows)
    row = fit_methods.photograph_check(effect, tmp_path)
    assert row["goals_met"], row
    assert row["strong_found"] == row["strong_rings"] >= 5


@pytest.mark.slow  # the README table: 13 photographs, about 10 s
def test_every_effect_of_the_readme_table_meets_the_goals(tmp_path):
    rows = fit_methods.photograph_table(tmp_path, seed=2)
    assert all(row["goals_met"] for row in rows), fit_methods.format_photograph_table(rows)


def test_one_bit_and_sixteen_bit_files_are_read(tmp_path):
    from PIL import Image

    rings = np.hypot(*np.mgrid[-100:100, -100:100]) % 30 < 3  # rings 3 px wide every 30 px
    Image.fromarray(rings).convert("1").save(tmp_path / "one.png")
    found = rings_from_image(tmp_path / "one.png")
    assert found.sizes["ring"] >= 3
    # the rings' pixels span r in [30 k, 30 k + 3): centroids at 30 k + 1.5 (the innermost, a disc, is no ring)
    np.testing.assert_allclose(found["radius"].values[-3:], [91.5, 61.5, 31.5], atol=0.3)
    grey = (synthetic_deposit_image(PINNED, pixels=256, radius_pixels=100.0, seed=1) * 65535).astype(np.uint16)
    Image.fromarray(grey).save(tmp_path / "sixteen.png")
    reference = rings_from_image(grey)["radius"].values
    np.testing.assert_allclose(rings_from_image(tmp_path / "sixteen.png")["radius"].values, reference, atol=1e-9)


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header says width x height (grey, 8 bit), with a token image stream: what a reader sees first."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 16)) + chunk(b"IEND", b"")
    )


def test_a_huge_png_is_refused_before_it_is_decoded(tmp_path):
    path = tmp_path / "huge.png"
    path.write_bytes(_png_header(20000, 20000))
    with pytest.raises(ValueError, match=r"more than .* pixels.*raise PIL.Image.MAX_IMAGE_PIXELS"):
        rings_from_image(path)
    path.write_bytes(_png_header(12000, 12000))  # under Pillow's guard, over ours
    with pytest.raises(ValueError, match=r"12000 x 12000 = 144,000,000 pixels, more than the limit.*MAX_PIXELS"):
        rings_from_image(path)


def test_a_huge_array_is_refused_before_it_is_converted():
    huge = np.zeros((20000, 20000), dtype=np.float32)  # 1.6 GB of untouched (lazily zeroed) pages
    with pytest.raises(ValueError, match="400,000,000 pixels, more than the limit"):
        rings_from_image(huge)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"center": (1e9, 1e9)}, r"center=\(1000000000.0, 1000000000.0\) is outside the image"),
        ({"center": (-3.0, 10.0)}, "outside the image: x must be in"),
        ({"center": "a,b"}, "must be two finite numbers"),
        ({"smoothing": 1e308}, r"smoothing=1e\+308 is outside the allowed range"),
        ({"smoothing": 5e-324}, r"smoothing=5e-324 is outside the allowed range: 0 \(none\) or"),
        ({"smoothing": 1e-300}, "smoothing=1e-300"),
        ({"prominence": 1e308}, "prominence="),
        ({"min_width": 1e308}, "min_width="),
        ({"pixel_size": 1e308}, "pixel_size="),
    ],
)
def test_wild_settings_are_refused_in_our_words(light_on_dark, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rings_from_image(light_on_dark, **kwargs)


@settings(max_examples=40, deadline=None)
@given(smoothing=st.floats(min_value=0.0, allow_nan=False, allow_infinity=False, allow_subnormal=True))
def test_any_smoothing_is_refused_or_used(smoothing):
    image = synthetic_deposit_image(PINNED, pixels=64, radius_pixels=25.0, supersample=1, seed=0)
    try:
        found = rings_from_image(image, smoothing=smoothing)
    except ValueError as err:
        assert "smoothing=" in str(err)
        assert smoothing > 50.0 or 0.0 < smoothing < 0.05
        return
    assert smoothing == 0.0 or 0.05 <= smoothing <= 50.0
    radii = found["radius"].values
    assert np.isfinite(radii).all() and (radii > 0).all() and (radii < 64).all()


@settings(max_examples=15, deadline=None)
@given(height=st.integers(16, 40), width=st.integers(16, 100_000), seed=st.integers(0, 3))
def test_images_of_any_shape_give_no_ring_or_a_clear_error(height, width, seed):
    # noise only (no deposit) at any aspect ratio: a 16 x 100000 strip once failed inside numpy
    image = 0.5 + np.random.default_rng(seed).normal(0.0, 0.02, (height, width))
    try:
        found = rings_from_image(image)
    except ValueError as err:
        assert f"image of {height} x {width} pixels is more than 10 times as long" in str(err)
        assert width > 10 * height
        return
    assert found.attrs["ring_count"] == 0, found["radius"].values


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda p: p.write_bytes(b""), "is an empty file"),
        (lambda p: p.write_text("not an image"), "cannot be read as an image"),
    ],
)
def test_files_that_are_no_image_are_refused(tmp_path, make, match):
    path = tmp_path / "deposit.png"
    make(path)
    with pytest.raises(ValueError, match=match):
        rings_from_image(path)


@pytest.mark.slow  # ~5 s: the quick tier keeps to its 2-minute budget
def test_constant_and_noise_only_images_have_no_rings():
    assert rings_from_image(np.full((100, 100), 0.3)).attrs["ring_count"] == 0
    assert rings_from_image(np.zeros((100, 100), dtype=np.uint8)).attrs["message"].startswith("no rings")
    for seed in range(4):  # seed 0 once gave a ring of CNR 0.18 against a base 100 px away
        noise = np.random.default_rng(seed).uniform(0.0, 1.0, (400, 400))
        found = rings_from_image(noise)
        assert found.attrs["ring_count"] == 0, (seed, found["radius"].values)
