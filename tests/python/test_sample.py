"""bbn.sample against the CLI: the same samples for the same seed and options (exactly: the CLI's
CSV holds shortest round-trip floats), the same report keys, to_csv the CLI's bytes, and the GIL
released while it samples."""
import json
import math
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import bbn

CLI = os.environ["BBN_CLI"]
DATA = Path(os.environ["BBN_SOURCE_DIR"]) / "data"
CAMERA = DATA / "camera.png"
COFFEE = DATA / "coffee.png"
# Keys whose values are timings (they may differ, not be missing); `threads` says how many ran.
TIMING = {"seconds", "samples_per_second", "relax_seconds", "peak_memory_mib", "threads"}


def cli_sample(tmp_path, *args):
    """`bbn sample ARGS -o points.csv --report r.json`: (the CSV's array, its bytes, the report)."""
    csv, rep = tmp_path / "cli.csv", tmp_path / "cli.json"
    subprocess.run([CLI, "sample", *map(str, args), "-o", csv, "--report", rep], check=True,
                   capture_output=True)
    return (np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2), csv.read_bytes(),
            json.loads(rep.read_text()))


def columns(s):
    """A SampleSet as the CLI's CSV columns: x, y, features, radius."""
    parts = [s.positions, s.features]
    if s.radius is not None:
        parts.append(s.radius[:, None])
    return np.hstack(parts)


def same_as_cli(tmp_path, s, cli_args, array=False):
    """Asserts exact equality of samples and equal report keys (values too, but timings). An
    array domain has no image path: the report has no `image` key."""
    pts, raw, rep = cli_sample(tmp_path, *cli_args)
    if array:
        del rep["image"]
    assert columns(s).shape == pts.shape
    assert np.array_equal(columns(s), pts)
    assert set(s.report) == set(rep)
    for k in set(rep) - TIMING:
        assert s.report[k] == rep[k], k
    return raw


def test_torus_blue_noise(tmp_path):
    s = bbn.sample(3000, domain="torus", sigma_v=math.inf, seed=7)
    assert s.positions.shape == (3000, 2) and s.positions.dtype == np.float64
    assert s.features.shape == (3000, 0) and s.radius is None and len(s) == 3000
    raw = same_as_cli(tmp_path, s, ["--domain", "torus", "-n", 3000, "--sigma-v", "inf",
                                    "--seed", 7])
    # to_csv goes through the CLI's writer: the same bytes.
    out = tmp_path / "py.csv"
    s.to_csv(out)
    assert out.read_bytes() == raw
    assert s.report["n"] == 3000 and s.report["conflicts"] == 0 and s.report["rho"] >= 0.75


def test_sigma_v_spellings_and_threads():
    a = bbn.sample(500, domain="torus", sigma_v=math.inf, seed=2)
    b = bbn.sample(500, domain="torus", sigma_v="inf", seed=2, threads=1)
    c = bbn.sample(500, domain="torus", sigma_v=math.inf, seed=3)
    assert np.array_equal(a.positions, b.positions)
    assert b.report["threads"] == 1
    assert not np.array_equal(a.positions, c.positions)


def test_square_step_bilateral(tmp_path):
    s = bbn.sample(1500, domain="square", feature="step", sigma_v=9)
    assert s.features.shape == (1500, 1)
    same_as_cli(tmp_path, s, ["--domain", "square", "--feature", "step", "-n", 1500,
                              "--sigma-v", 9])


def test_camera_path_and_uint8_array(tmp_path):
    args = ["--domain", f"image:{CAMERA}", "-n", 1500]
    by_path = bbn.sample(1500, domain=CAMERA)  # a pathlib.Path
    same_as_cli(tmp_path, by_path, args)
    by_name = bbn.sample(1500, domain=f"image:{CAMERA}")
    assert np.array_equal(by_name.positions, by_path.positions)
    img = np.asarray(Image.open(CAMERA))
    assert img.dtype == np.uint8 and img.ndim == 2
    by_array = bbn.sample(1500, domain=img)
    assert np.array_equal(columns(by_array), columns(by_path))
    assert "image" not in by_array.report and by_array.report["domain"] == "image"


def test_colour_array_grey_and_rgb(tmp_path):
    img = np.asarray(Image.open(COFFEE).convert("RGB"))
    grey = bbn.sample(800, domain=img)  # grey from colour: the CLI's 8-bit luma
    same_as_cli(tmp_path, grey, ["--domain", f"image:{COFFEE}", "-n", 800], array=True)
    rgb = bbn.sample(800, domain=img, feature="rgb", sigma_v=12)
    assert rgb.features.shape == (800, 3)
    same_as_cli(tmp_path, rgb, ["--domain", f"image:{COFFEE}", "--feature", "rgb", "-n", 800,
                                "--sigma-v", 12], array=True)


def test_adaptive_darkness(tmp_path):
    s = bbn.sample(1500, domain=str(CAMERA), importance="darkness", conflict="min")
    assert s.radius is not None and s.radius.shape == (1500,) and s.report["adaptive"]
    same_as_cli(tmp_path, s, ["--domain", f"image:{CAMERA}", "--importance", "darkness",
                              "--conflict", "min", "-n", 1500])
    # The same map as a float32 array, 1 − g/255 computed in float32 as the CLI computes it: the
    # same samples.
    grey = np.asarray(Image.open(CAMERA)).astype(np.float32) / np.float32(255)
    dark = np.float32(1) - grey
    a = bbn.sample(1500, domain=CAMERA, importance=dark, conflict="min")
    assert np.array_equal(columns(a), columns(s))


def test_relax_lloyd(tmp_path):
    s = bbn.sample(300, domain=CAMERA, relax="lloyd", iterations=3)
    assert s.report["relax"] == "lloyd" and s.report["iterations"] == 3
    assert any("radius reduced" in n for n in s.notes)  # the CLI's note, not a warning
    same_as_cli(tmp_path, s, ["--domain", f"image:{CAMERA}", "-n", 300, "--relax", "lloyd",
                              "--iterations", 3])


def test_maximal_target(tmp_path):
    s = bbn.sample(domain="torus", sigma_v=math.inf, maximal_target=800)
    assert s.report["maximal"] and abs(len(s) - 800) <= 8  # within the 1 % tolerance
    same_as_cli(tmp_path, s, ["--domain", "torus", "--sigma-v", "inf", "--maximal-target", 800])


def test_anisotropy_and_sigma_v_map(tmp_path):
    s = bbn.sample(1500, domain="torus", sigma_v=math.inf, anisotropy="constant:3:30")
    assert s.report["anisotropy"]["spec"] == "constant:3:30"
    same_as_cli(tmp_path, s, ["--domain", "torus", "--sigma-v", "inf", "-n", 1500,
                              "--anisotropy", "constant:3:30"])
    m = bbn.sample(1500, domain=CAMERA, sigma_v_map="halves:0.5:inf")
    same_as_cli(tmp_path, m, ["--domain", f"image:{CAMERA}", "-n", 1500, "--sigma-v-map",
                              "halves:0.5:inf"])


def test_saturation_is_a_warning(tmp_path):
    with pytest.warns(RuntimeWarning, match="the domain saturated at radius 0.05"):
        s = bbn.sample(5000, domain="torus", sigma_v=math.inf, radius=0.05)
    assert len(s) < 5000 and s.report["saturated"]


def test_sample_set_from_arrays(tmp_path):
    p = np.random.default_rng(1).random((50, 2))
    s = bbn.SampleSet(p, features=p[:, 0].copy())
    assert np.array_equal(s.positions, p) and s.features.shape == (50, 1) and s.report == {}
    with pytest.raises(ValueError):
        s.positions[0, 0] = 1.0  # read-only view
    out = tmp_path / "a.csv"
    s.to_csv(out)
    assert np.array_equal(np.loadtxt(out, delimiter=",", skiprows=1), np.hstack([p, p[:, :1]]))


def test_gil_released():
    """Another Python thread runs while bbn.sample works: its ticks fall inside the call."""
    window = {}

    def work():
        window["t0"] = time.perf_counter()
        bbn.sample(150000, domain="torus", sigma_v=math.inf, threads=1)
        window["t1"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    inside = [x for x in ticks if window["t0"] + 0.02 < x < window["t1"] - 0.02]
    duration = window["t1"] - window["t0"]
    assert duration > 0.1
    # Held, the GIL would stop this thread for the whole call; released, it ticks every ms or so.
    assert len(inside) >= 0.25 * duration / 0.001 * 0.1, (len(inside), duration)


def test_docstrings_and_stubs():
    """Every function and class of the sampling and analysis parts has a docstring and a stub."""
    stubs = (Path(bbn.__file__).parent / "_bbn.pyi").read_text()
    for name in ("sample", "SampleSet", "rho", "spectrum", "radial", "dda", "Spectrum", "Dda"):
        obj = getattr(bbn, name)
        assert obj.__doc__ and len(obj.__doc__) > 100, name
        assert f"def {name}(" in stubs or f"class {name}:" in stubs, name
    # The signature's defaults are the CLI's (pybind11 prints them in the first line).
    first = bbn.sample.__doc__.splitlines()[0]
    for default in ("conflict: str = 'mean'", "iterations: int = 10", "rho_target: float = 0.75",
                    "max_radius_ratio: float = 8.0", "maximal_resolution: float = 0.0625",
                    "resolution: int = 1024"):
        assert default in first, default
