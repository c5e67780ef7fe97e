"""Sample blue noise and bilateral blue noise with bbn, and plot their spectra with Matplotlib.

    python3 examples/python/spectrum.py [OUTDIR]      (default out/examples)

Writes OUTDIR/spectrum.png: top, 4096 Poisson-disk samples on the torus (sigma_v = inf), their
Fourier power spectrum and its radial mean (the blue-noise ring: no low frequencies, a peak near
the mean spacing's frequency); bottom, 4096 bilateral samples on camera.png (sigma_v = 9, the
paper's value, gathering along the edges), their bilateral DDA (the differences between samples,
measured in the image's lifted metric: the ring of a blue-noise set again) and its radial mean.
"""
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bbn  # noqa: E402

CAMERA = Path(__file__).resolve().parents[2] / "data" / "camera.png"


def main(outdir: Path) -> Path:
    outdir.mkdir(parents=True, exist_ok=True)
    torus = bbn.sample(4096, domain="torus", sigma_v=math.inf, seed=1)
    spec = bbn.spectrum(torus)
    f, mean, _ = bbn.radial(spec)

    photo = bbn.sample(4096, domain=CAMERA, sigma_v=9, seed=1)
    dda = bbn.dda(photo, domain=CAMERA, sigma_v=9)
    r, dmean, _ = bbn.radial(dda)

    fig, ax = plt.subplots(2, 3, figsize=(13, 8.6))
    ax[0, 0].scatter(torus.positions[:, 0], torus.positions[:, 1], s=0.6, c="k")
    ax[0, 0].set(title=f"torus, N = {len(torus)}, rho = {torus.report['rho']:.3f}",
                 xlim=(0, 1), ylim=(1, 0), aspect="equal")
    ax[0, 1].imshow(np.sqrt(spec.power), extent=spec.extent, cmap="magma")
    ax[0, 1].set(title=f"power spectrum ({spec.frequencies}², sqrt)", xlabel="fx", ylabel="fy")
    ax[0, 2].plot(f, mean, lw=1)
    ax[0, 2].axhline(1, ls="--", c="grey", lw=0.8)
    ax[0, 2].set(title="radial mean", xlabel="frequency (cycles per side)", ylabel="power",
                 ylim=(0, None))

    p = photo.positions  # camera.png is square: the unit square
    ax[1, 0].scatter(p[:, 0], p[:, 1], s=0.6, c="k")
    ax[1, 0].set(title=f"camera.png, sigma_v = 9, rho = {photo.report['rho']:.3f}",
                 xlim=(0, 1), ylim=(1, 0), aspect="equal")
    ax[1, 1].imshow(dda.histogram, extent=dda.extent, cmap="gray", vmin=0, vmax=2)
    ax[1, 1].set(title=f"DDA ({dda.variant})", xlabel="dx (spacings)", ylabel="dy (spacings)")
    ax[1, 2].plot(r, dmean, lw=1)
    ax[1, 2].axhline(1, ls="--", c="grey", lw=0.8)
    ax[1, 2].set(title="DDA radial mean", xlabel="distance (spacings)", ylim=(0, None))
    fig.tight_layout()
    out = outdir / "spectrum.png"
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples")))
