"""The Python examples (examples/python/*.py), each run as a user runs it, writing its pictures
into a temporary folder; one test function per example."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

EXAMPLES = Path(os.environ["BBN_SOURCE_DIR"]) / "examples" / "python"


def run_example(name, outdir):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), str(outdir)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_spectrum_example(tmp_path):
    out = run_example("spectrum.py", tmp_path)
    png = tmp_path / "spectrum.png"
    assert out.strip() == str(png)
    img = np.asarray(Image.open(png).convert("L"))
    assert img.shape[0] > 500 and img.shape[1] > 800
    assert img.std() > 20  # not blank: points, a spectrum and plots were drawn
