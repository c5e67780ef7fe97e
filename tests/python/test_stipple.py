"""bbn.stipple against `bbn stipple` (the CLI is the oracle): the same dots, sizes and colours for
the same seed and options, from the path and from the uint8 array of the same PNG; the SVG byte for
byte; the render the CLI's PNG; the report's keys the CLI's; the measures the report's."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import bbn

CLI = os.environ["BBN_CLI"]
SOURCE = pathlib.Path(os.environ["BBN_SOURCE_DIR"])
CAMERA = SOURCE / "data" / "camera.png"
COFFEE = SOURCE / "data" / "coffee.png"
N = 2000
TIMING = {"seconds", "samples_per_second", "peak_memory_mib"}


def read_png(path):
    """An 8-bit PNG as a uint8 array, decoded by Pillow (independent of bbn's reader)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im).copy()


def cli_stipple(tmp_path, image, *args):
    """Runs `bbn stipple` and returns (points array, SVG text, PNG path, report dict)."""
    svg, png = tmp_path / "cli.svg", tmp_path / "cli.png"
    csv, rep = tmp_path / "cli.csv", tmp_path / "cli.json"
    subprocess.run([CLI, "stipple", str(image), *args, "--svg", str(svg), "--png", str(png),
                    "--points", str(csv), "--report", str(rep)], check=True,
                   capture_output=True)
    with open(csv) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    cols = {name: data[:, i] for i, name in enumerate(header)}
    return cols, svg.read_text(), png, json.loads(rep.read_text())


def pixels(cols):
    """points.csv's positions (the unit-area domain's coordinates) in pixels: the domain's pixel
    is 1 / sqrt(W H) (PlanarDomain::from_raster), divided out as StippleResult::x_px does."""
    w, h = cols["image_width_px"][0], cols["image_height_px"][0]
    size = 1.0 / np.sqrt(w * h)
    return np.column_stack([cols["x"] / size, cols["y"] / size])


@pytest.fixture(scope="module")
def camera_cli(tmp_path_factory):
    return cli_stipple(tmp_path_factory.mktemp("camera"), CAMERA, "-n", str(N), "--seed", "7")


def test_path_gives_the_cli_dots_svg_and_report(camera_cli):
    cols, svg, _, report = camera_cli
    s = bbn.stipple(CAMERA, N, seed=7)
    assert len(s) == N and s.positions.shape == (N, 2) and s.positions.dtype == np.float64
    assert np.array_equal(s.positions, pixels(cols))
    assert np.array_equal(s.sizes, cols["dot_radius_px"])
    assert s.colors is None
    assert (s.width, s.height) == (512, 512)
    assert s.svg() == svg
    assert set(s.report) == set(report)
    for k in set(report) - TIMING - {"image", "svg", "png", "threads"}:
        assert s.report[k] == report[k], k


def test_uint8_array_gives_the_same_dots_as_the_file(camera_cli):
    cols, svg, _, _ = camera_cli
    a = read_png(CAMERA)
    assert a.shape == (512, 512) and a.dtype == np.uint8
    s = bbn.stipple(a, N, seed=7)
    assert np.array_equal(s.positions, pixels(cols))
    assert s.svg() == svg
    assert s.report["image"] == "<array>"


def test_rgb_array_gives_the_dots_of_the_colour_file(tmp_path):
    # A colour image with grey options: the CLI reads the file as grey (stb's 8-bit luma); the
    # array of the same PNG must give the same dots.
    cols, svg, _, _ = cli_stipple(tmp_path, COFFEE, "-n", "800", "--seed", "3")
    a = read_png(COFFEE)
    assert a.shape == (400, 600, 3) and a.dtype == np.uint8
    s = bbn.stipple(a, 800, seed=3)
    assert np.array_equal(s.positions, pixels(cols))
    assert s.svg() == svg


def test_render_is_the_cli_png_and_its_ink_the_report(camera_cli, tmp_path):
    _, _, png, report = camera_cli
    s = bbn.stipple(CAMERA, N, seed=7)
    r = s.render()
    assert r.shape == (512, 512) and r.dtype == np.float32
    # The CLI's PNG is the render quantised to 8 bits.
    assert np.array_equal(np.round(r * 255).astype(np.uint8), read_png(png).reshape(r.shape))
    # Mean ink: 1 − the mean of the render, what the report's mean_ink measures.
    assert abs((1 - float(r.mean())) - report["mean_ink"]) < 1e-4
    # The dots' ink follows the image's darkness (the density size rule's aim): within 10 %.
    assert abs(report["mean_ink"] / report["mean_darkness"] - 1) < 0.1
    s.save(tmp_path / "a.svg")
    assert (tmp_path / "a.svg").read_text() == s.svg()
    s.save(tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes() == png.read_bytes()


def test_measures_are_the_report_measure_keys(camera_cli):
    _, _, _, report = camera_cli
    s = bbn.stipple(CAMERA, N, seed=7)
    keys = {"tone_psnr", "tone_ssim", "tone_mae", "tone_sigma_px", "mean_ink", "edge_fraction",
            "edge_area_fraction", "edge_coverage", "edge_distance_px", "edge_pixels",
            "overlap_fraction"}
    assert set(s.measures) == keys
    for k in keys:
        assert s.measures[k] == report[k], k


def test_colour_tone_and_options_match_the_cli(tmp_path):
    args = ["-n", "800", "--color", "--feature", "rgb", "--dots", "uniform", "--gamma", "0.8",
            "--levels", "0.1:0.9", "--sigma-v", "12.5", "--conflict", "min"]
    cols, svg, _, report = cli_stipple(tmp_path, COFFEE, *args)
    s = bbn.stipple(COFFEE, 800, color=True, feature="rgb", dots="uniform", gamma=0.8,
                    levels=(0.1, 0.9), sigma_v=12.5, conflict="min", threads=1)
    assert s.svg() == svg
    assert s.colors.shape == (800, 3)
    assert np.array_equal(s.colors, np.column_stack([cols["dot_red"], cols["dot_green"], cols["dot_blue"]]))
    assert np.array_equal(s.positions, pixels(cols)) and np.array_equal(s.sizes, cols["dot_radius_px"])
    assert set(s.report) == set(report)
    assert s.report["tone"] == report["tone"] and s.report["threads"] == 1


def test_threads_do_not_change_the_dots():
    a = bbn.stipple(CAMERA, 1000, threads=1)
    b = bbn.stipple(CAMERA, 1000, threads=None)
    assert np.array_equal(a.positions, b.positions)
    assert "1000 dots" in repr(a)
