"""rings_from_image: ring radii from a top view of a deposit, checked on rendered deposits.

The images are rendered from the model's own deposit profile
(`comparisons.fit_methods.synthetic_deposit_image`: blur, saturating optical density, pixel
integration, noise, an off-centre drop), so the true radii are the model's pinning radii.
"""

import math

import numpy as np
import pytest

import reduced
from comparisons.fit_methods import synthetic_deposit_image
from reduced import Scene, fit_rings, rings_from_image
from reduced.image import _azimuthal_profile, _substrate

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
    assert found.attrs["message"].startswith("no rings: no deposit")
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


def test_a_file_that_is_no_image_is_refused(tmp_path):
    path = tmp_path / "deposit.png"
    path.write_text("not an image")
    with pytest.raises(ValueError, match="cannot be read as an image"):
        rings_from_image(path)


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


def test_the_substrate_is_read_off_the_border():
    # a disc 0.5 above a background of 0.3 with noise 0.02: median and robust spread of the
    # border, and the polarity from the larger excursion (light disc: +1; the negative image: -1)
    rng = np.random.default_rng(3)
    y, x = np.mgrid[:300, :300]
    image = 0.3 + rng.normal(0.0, 0.02, (300, 300)) + np.where(np.hypot(x - 150.0, y - 150.0) < 100.0, 0.5, 0.0)
    for picture, background, polarity in ((image, 0.3, 1.0), (1.0 - image, 0.7, -1.0)):
        level, noise, sign, signal = _substrate(picture)
        assert level == pytest.approx(background, abs=3e-3)  # the border's median, 1500 pixels
        assert noise == pytest.approx(0.02, rel=0.05)
        assert sign == polarity
        assert float(np.median(signal[140:160, 140:160])) == pytest.approx(0.5, abs=5e-3)  # the deposit, positive
