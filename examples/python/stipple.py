"""Stipple data/camera.png with bbn, save the SVG and PNG `bbn stipple` would write, and show the
photograph beside its stippling and a close-up of the dots with Matplotlib.

    /usr/bin/python3 examples/python/stipple.py [OUTDIR] [N]

writes OUTDIR/camera.stipple.svg, OUTDIR/camera.stipple.png and OUTDIR/stipple_figure.png
(OUTDIR defaults to out/examples, N to 20000).
"""
import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bbn  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
IMAGE = pathlib.Path(os.environ.get("BBN_SOURCE_DIR", HERE.parent.parent)) / "data" / "camera.png"


def main(outdir="out/examples", n=20000):
    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    s = bbn.stipple(IMAGE, n, seed=1)  # the same dots as `bbn stipple data/camera.png -n N`
    s.save(out / "camera.stipple.svg")
    s.save(out / "camera.stipple.png")
    m = s.measures
    print(f"{s!r}: tone PSNR {m['tone_psnr']:.1f} dB, SSIM {m['tone_ssim']:.3f}, "
          f"{100 * m['edge_fraction']:.0f} % of the dots near an edge "
          f"(random dots: {100 * m['edge_area_fraction']:.0f} %)")

    photo = plt.imread(IMAGE)
    fig, ax = plt.subplots(1, 3, figsize=(15, 5.4))
    ax[0].imshow(photo, cmap="gray", vmin=0, vmax=1)
    ax[0].set_title("data/camera.png")
    ax[1].imshow(s.render(), cmap="gray", vmin=0, vmax=1)
    ax[1].set_title(f"bbn.stipple: {len(s)} dots (render)")
    # A close-up drawn from the arrays: each dot a disc of its own radius, in pixels.
    x0, y0, w = 180, 60, 120
    pick = ((s.positions[:, 0] > x0 - 10) & (s.positions[:, 0] < x0 + w + 10)
            & (s.positions[:, 1] > y0 - 10) & (s.positions[:, 1] < y0 + w + 10))
    for (x, y), r in zip(s.positions[pick], s.sizes[pick]):
        ax[2].add_patch(plt.Circle((x, y), r, color="black", lw=0))
    ax[2].set_xlim(x0, x0 + w)
    ax[2].set_ylim(y0 + w, y0)
    ax[2].set_aspect("equal")
    ax[2].set_title(f"close-up: positions and sizes ({pick.sum()} dots)")
    for a in ax:
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(out / "stipple_figure.png", dpi=100)
    plt.close(fig)
    return s


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/examples",
         int(sys.argv[2]) if len(sys.argv) > 2 else 20000)
