"""bbn.rho, bbn.spectrum, bbn.radial and bbn.dda against closed forms, brute force and the CLI's
`bbn analyze` on the same points."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

import bbn

CLI = os.environ["BBN_CLI"]


def hex_lattice(a, rows, cols):
    """A hexagonal lattice of spacing a: every point's nearest neighbours are exactly a away."""
    j, i = np.mgrid[0:rows, 0:cols]
    x = (i + 0.5 + 0.5 * (j % 2)) * a
    y = (j + 0.5) * a * math.sqrt(3) / 2
    return np.ascontiguousarray(np.column_stack([x.ravel(), y.ravel()]))


def test_rho_hexagonal_lattice_closed_form():
    a = 0.05
    p = hex_lattice(a, 20, 18)  # inside the unit square
    n = len(p)
    r = bbn.rho(p, domain="square")
    # ρ = d_min / d_max, d_max = √(2A/(√3 N)) with A = 1 and d_min = a: a·√(√3 N / 2).
    expected = a * math.sqrt(math.sqrt(3) * n / 2)
    assert r["rho"] == pytest.approx(expected, rel=1e-12)
    assert r["rho_spatial"] == pytest.approx(expected, rel=1e-12)
    assert r["rho_mean_nn"] == pytest.approx(expected, rel=1e-12)  # every nn distance is a
    assert r["n"] == n and r["sigma_v"] == "inf"
    # Over the lattice's own area N·(√3/2)·a² the densest packing is the lattice: ρ = 1.
    own = bbn.rho(p, domain="square", area=n * math.sqrt(3) / 2 * a * a)
    assert own["rho"] == pytest.approx(1.0, rel=1e-12)


def test_rho_torus_brute_force():
    p = np.random.default_rng(5).random((300, 2))
    d = np.abs(p[:, None, :] - p[None, :, :])
    d = np.minimum(d, 1 - d)  # the torus wraps
    dist = np.sqrt((d ** 2).sum(-1))
    np.fill_diagonal(dist, np.inf)
    d_max = math.sqrt(2 / (math.sqrt(3) * len(p)))
    r = bbn.rho(p)  # torus by default
    assert r["rho"] == pytest.approx(dist.min() / d_max, rel=1e-12)
    assert r["rho_mean_nn"] == pytest.approx(dist.min(axis=1).mean() / d_max, rel=1e-12)


def test_spectrum_of_two_points_closed_form():
    # P(f) = |e^{-2πi f·x1} + e^{-2πi f·x2}|² / 2 = 1 + cos(2π f·(x1 − x2)); DC removed (0).
    p = np.array([[0.1, 0.2], [0.35, 0.2]])
    s = bbn.spectrum(p, frequencies=16, method="exact")
    fy, fx = np.mgrid[-8:8, -8:8]
    expected = 1 + np.cos(2 * np.pi * (fx * -0.25))
    expected[8, 8] = 0
    assert s.power.shape == (16, 16) and s.frequencies == 16
    assert np.allclose(s.power, expected, atol=1e-12)
    assert np.array_equal(np.asarray(s), s.power)
    assert s.extent == (-8.5, 7.5, 7.5, -8.5)


def cli_analyze(tmp_path, files, *args):
    rep, rad = tmp_path / "a.json", tmp_path / "radial.csv"
    subprocess.run([CLI, "analyze", *map(str, files), *map(str, args), "--report", rep,
                    "--radial", rad], check=True, capture_output=True)
    table = np.genfromtxt(rad, delimiter=",", skip_header=1)
    return json.loads(rep.read_text()), table


def same_table(radial, table):
    for col, arr in zip(table.T, radial):
        assert arr.shape == col.shape
        assert np.array_equal(np.isnan(arr), np.isnan(col))
        ok = ~np.isnan(col)
        # The CSV prints 9 significant digits ({:.9g}): Python's values printed so are its values.
        printed = np.array([float(f"{v:.9g}") for v in arr[ok]])
        assert np.array_equal(printed, col[ok])


def test_spectrum_and_radial_equal_the_cli(tmp_path):
    a = bbn.sample(1500, domain="torus", sigma_v=math.inf, seed=1)
    b = bbn.sample(1500, domain="torus", sigma_v=math.inf, seed=2)
    a.to_csv(tmp_path / "a.csv")
    b.to_csv(tmp_path / "b.csv")
    for sets, files, opts in [(a, ["a.csv"], []),
                              ([a, b], ["a.csv", "b.csv"], ["--frequencies", 64,
                                                            "--spectrum-method", "exact"])]:
        rep, table = cli_analyze(tmp_path, [tmp_path / f for f in files], "--domain", "torus",
                                 "--sigma-v", "inf", *opts)
        kw = {"frequencies": 64, "method": "exact"} if opts else {}
        s = bbn.spectrum(sets, **kw)
        for k, v in s.report.items():
            assert rep[k] == v, k
        assert s.sets == len(files)
        same_table(bbn.radial(s), table)
    # ρ of one set: the CLI's values (the same code on the same points, read back exactly).
    r = bbn.rho(a)
    rep, _ = cli_analyze(tmp_path, [tmp_path / "a.csv"], "--domain", "torus", "--sigma-v", "inf")
    for k in ("rho", "rho_mean_nn", "rho_spatial", "rho_mean_nn_spatial", "n"):
        assert r[k] == rep[k], k


def test_bilateral_rho_and_dda_equal_the_cli(tmp_path):
    s = bbn.sample(1500, domain="square", feature="step", sigma_v=9)
    s.to_csv(tmp_path / "s.csv")
    rep, table = cli_analyze(tmp_path, [tmp_path / "s.csv"], "--domain", "square", "--feature",
                             "step", "--sigma-v", 9, "--dda", tmp_path / "d.png")
    r = bbn.rho(s, domain="square", feature="step", sigma_v=9)
    for k in ("rho", "rho_mean_nn", "rho_spatial", "rho_mean_nn_spatial"):
        assert r[k] == rep[k], k
    assert r["rho"] != r["rho_spatial"]  # the bilateral ρ is over A_M
    # The same from arrays: positions and features given separately.
    r2 = bbn.rho(np.ascontiguousarray(s.positions), np.ascontiguousarray(s.features),
                 domain="square", feature="step", sigma_v=9)
    assert r2["rho"] == r["rho"]
    d = bbn.dda(s, domain="square", feature="step", sigma_v=9)
    assert d.variant == "bilateral" and d.histogram.shape == (161, 161)
    for k, v in d.report.items():
        assert rep[k] == v, k
    same_table(bbn.radial(d), table)
    assert d.histogram.mean() == pytest.approx(1.0, rel=0.05)  # normalised to mean 1


def test_uniform_dda_of_white_noise_is_flat():
    p = np.random.default_rng(3).random((4000, 2))
    d = bbn.dda(p)  # torus, σv = ∞: uniform
    assert d.variant == "uniform"
    radius, mean, _ = bbn.radial(d)
    assert radius[0] == 0
    # White noise: no exclusion zone, the radial mean near 1 at every distance.
    assert np.all(np.abs(mean[5:40] - 1) < 0.2)


def test_radial_refuses_other_things():
    with pytest.raises(TypeError, match="bbn.Spectrum or a bbn.Dda"):
        bbn.radial(np.zeros((4, 4)))


def test_surface_rho_closed_form_and_cli(tmp_path):
    # A flat hexagonal lattice in R³ (z = 0.3, normals all +z): the spatial ρ is the planar closed
    # form over the given area, and the bilateral one too (the normals never differ).
    a = 0.05
    flat = hex_lattice(a, 20, 18)
    n = len(flat)
    p = np.ascontiguousarray(np.column_stack([flat, np.full(n, 0.3)]))
    normals = np.ascontiguousarray(np.tile([0.0, 0.0, 1.0], (n, 1)))
    expected = a * math.sqrt(math.sqrt(3) * n / 2)
    r = bbn.rho(p)
    assert r["domain"] == "surface" and r["area"] == 1 and r["lifted_area"] is None
    assert r["rho"] == pytest.approx(expected, rel=1e-12)
    b = bbn.rho(p, normals, sigma_v=9, lifted_area=2.0)
    assert b["rho"] == pytest.approx(expected / math.sqrt(2), rel=1e-12)  # d_max ∝ √A_M
    assert b["rho_spatial"] == pytest.approx(expected, rel=1e-12)
    # Random samples with random normals: the values bbn analyze gives for the same PLY file.
    rng = np.random.default_rng(2)
    q = rng.random((400, 3))
    nq = rng.normal(size=(400, 3))
    nq /= np.linalg.norm(nq, axis=1)[:, None]
    ply = tmp_path / "s.ply"
    with open(ply, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 400\n")
        f.write("".join(f"property double {c}\n" for c in ("x", "y", "z", "nx", "ny", "nz")))
        f.write("end_header\n")
        for row in np.hstack([q, nq]):
            f.write(" ".join(repr(float(v)) for v in row) + "\n")
    rep = tmp_path / "s.json"
    subprocess.run([CLI, "analyze", ply, "--sigma-v", "9", "--lifted-area", "1.5", "--area", "2",
                    "--report", rep], check=True, capture_output=True)
    cli = json.loads(rep.read_text())
    py = bbn.rho(q, nq, sigma_v=9, lifted_area=1.5, area=2)
    for k in ("n", "rho", "rho_mean_nn", "rho_spatial", "rho_mean_nn_spatial", "area",
              "lifted_area", "feature", "domain", "sigma_v"):
        assert py[k] == cli[k], k
