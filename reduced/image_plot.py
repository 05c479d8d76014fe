"""The figure a user looks at to trust `rings_from_image`: the detected rings and centre over the photograph."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .image import load_image
from .plotting import pyplot

#: the longest side of the image as drawn (pixels of the figure's raster; larger images are binned)
DRAWN_SIDE = 1200


def plot_image_rings(image, rings: xr.Dataset, path=None):
    """The image in grey with each detected ring's ellipse, the centre and the radii in the legend.

    `image` is what was given to `rings_from_image` (an array or a file), `rings` its result.
    The left panel is the whole image; the right zooms on the outermost ring's edge, where a
    misplaced centre or a wrong axis ratio shows as a ring drawn off the deposit's ring.
    Saved to `path` if given.
    """
    from matplotlib.patches import Ellipse  # imported here: matplotlib only when drawing

    data, source = load_image(image)
    step = max(1, int(np.ceil(max(data.shape) / DRAWN_SIDE)))
    shown = data[::step, ::step]
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 6.2), constrained_layout=True)
    attrs = rings.attrs
    cx, cy = attrs["center_x"], attrs["center_y"]
    q, angle = attrs["axis_ratio"], attrs["major_axis_angle"]
    radii = rings["radius_pixels"].values
    with np.errstate(divide="ignore", invalid="ignore"):
        uncertainty = rings["radius_uncertainty"].values / rings["radius"].values * radii
    low, high = np.percentile(shown, [0.5, 99.5])
    for k, ax in enumerate(axes):
        ax.imshow(
            shown,
            cmap="gray",
            vmin=low,
            vmax=high if high > low else low + 1.0,
            extent=(-0.5, data.shape[1] - 0.5, data.shape[0] - 0.5, -0.5),
            interpolation="nearest" if k else "antialiased",
        )
        for j, r in enumerate(radii):
            ax.add_patch(
                Ellipse(
                    (cx, cy),
                    2.0 * r,
                    2.0 * q * r,
                    angle=angle,
                    fill=False,
                    color=f"C{j % 10}",
                    lw=1.0 if k == 0 else 1.5,
                    ls="--" if k else "-",
                    label=f"ring {j + 1}: {r:.1f} +- {uncertainty[j]:.2f} px" if k == 0 else None,
                )
            )
        if np.isfinite(cx):
            ax.plot(cx, cy, "+", color="C3", ms=14, mew=2, label="centre" if k == 0 else None)
        ax.set(xlabel="x (pixels)", ylabel="y (pixels)")
    if radii.size:
        # the zoom: the outermost ring where it is furthest along the major axis, inside the frame
        r0 = radii[0]
        half = max(25.0, 0.12 * r0)
        direction = np.radians(angle)
        for sign in (1.0, -1.0):
            x, y = cx + sign * r0 * np.cos(direction), cy + sign * r0 * np.sin(direction)
            if 0 <= x < data.shape[1] and 0 <= y < data.shape[0]:
                break
        axes[1].set(xlim=(x - half, x + half), ylim=(y + half, y - half))
        axes[1].set_title("the outermost ring's edge, zoomed (dashed: the ring as detected)", fontsize="medium")
    axes[0].legend(loc="upper right", fontsize="x-small", framealpha=0.8)
    axes[0].set_title(
        f"{len(radii)} rings; centre ({cx:.1f}, {cy:.1f}) px, axis ratio {q:.4f} at {angle:.0f} deg"
        f" ({attrs['polarity']}, noise {attrs['noise']:.3g})",
        fontsize="medium",
    )
    fig.suptitle(f"rings_from_image: {source}", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=100)
        plt.close(fig)
    return fig
