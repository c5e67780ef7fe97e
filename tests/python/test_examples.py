"""The Python examples (examples/python/*.py) run as a user runs them, with a small N, and write
the pictures they promise."""
import os
import pathlib
import subprocess
import sys

SOURCE = pathlib.Path(os.environ["BBN_SOURCE_DIR"])
EXAMPLES = SOURCE / "examples" / "python"


def run_example(name, outdir, *args):
    subprocess.run([sys.executable, str(EXAMPLES / name), str(outdir), *map(str, args)],
                   check=True, capture_output=True, env=os.environ | {"MPLBACKEND": "Agg"})


def png_size(path):
    from PIL import Image

    with Image.open(path) as im:
        return im.size


def test_stipple_example(tmp_path):
    run_example("stipple.py", tmp_path, 3000)
    svg = (tmp_path / "camera.stipple.svg").read_text()
    assert svg.count("<circle") == 3000
    assert png_size(tmp_path / "camera.stipple.png") == (512, 512)
    assert png_size(tmp_path / "stipple_figure.png")[0] > 1000


def test_mesh_example(tmp_path):
    run_example("mesh.py", tmp_path, 1500)
    assert png_size(tmp_path / "mesh_figure.png")[0] > 1000
