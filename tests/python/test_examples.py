"""The Python examples (examples/python/*.py), each run as a user runs it (with a small N where it
takes one), writing its pictures into a temporary folder; one test function per example."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

EXAMPLES = Path(os.environ["BBN_SOURCE_DIR"]) / "examples" / "python"


def run_example(name, outdir, *args):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), str(outdir), *map(str, args)],
                       capture_output=True, text=True, timeout=120,
                       env=os.environ | {"MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    return r.stdout


def png_size(path):
    with Image.open(path) as im:
        return im.size


def test_spectrum_example(tmp_path):
    out = run_example("spectrum.py", tmp_path)
    png = tmp_path / "spectrum.png"
    assert out.strip() == str(png)
    img = np.asarray(Image.open(png).convert("L"))
    assert img.shape[0] > 500 and img.shape[1] > 800
    assert img.std() > 20  # not blank: points, a spectrum and plots were drawn


def test_stipple_example(tmp_path):
    run_example("stipple.py", tmp_path, 3000)
    svg = (tmp_path / "camera.stipple.svg").read_text()
    assert svg.count("<circle") == 3000
    assert png_size(tmp_path / "camera.stipple.png") == (512, 512)
    assert png_size(tmp_path / "stipple_figure.png")[0] > 1000


def test_mesh_example(tmp_path):
    run_example("mesh.py", tmp_path, 1500)
    assert png_size(tmp_path / "mesh_figure.png")[0] > 1000
