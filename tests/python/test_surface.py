"""bbn.mesh_sample and bbn.cloud_sample against `bbn mesh` (the CLI is the oracle: the same
samples for the same seed, from a file and from arrays, and the same report keys), and against
closed forms: every sample on the unit cube's or the plane's surface, unit normals equal to the
face's away from the cube's edges."""
import json
import os
import subprocess

import numpy as np
import pytest

import bbn

CLI = os.environ["BBN_CLI"]
# The surface domain stores its triangles and points as float32 (bbn/domain/surface_domain.hpp): a
# sample lies on the input surface to float32 rounding of coordinates of size ~1 (a few 1e-8),
# five orders of magnitude below the sample spacing.
ON_SURFACE = 4 * float(np.finfo(np.float32).eps)
TIMING = {"seconds", "samples_per_second", "peak_memory_mib", "load_seconds", "prepare_seconds",
          "sampling_seconds"}

# The unit cube [0, 1]^3: 8 corners, 12 triangles wound outwards.
CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.float64)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [0, 4, 7], [0, 7, 3]])


def write_off(path, v, f):
    with open(path, "w") as out:
        out.write(f"OFF\n{len(v)} {len(f)} 0\n")
        for p in v:
            out.write(" ".join(repr(float(x)) for x in p) + "\n")
        for t in f:
            out.write("3 " + " ".join(str(int(i)) for i in t) + "\n")


def cli_mesh(tmp_path, input_path, *args):
    csv, rep = tmp_path / "cli.csv", tmp_path / "cli.json"
    subprocess.run([CLI, "mesh", str(input_path), *args, "-o", str(csv), "--report", str(rep)],
                   check=True, capture_output=True)
    return np.loadtxt(csv, delimiter=",", skiprows=1), json.loads(rep.read_text())


def plane(k=21):
    """A tilted plane z = 0.3 x + 0.2 y over [0, 2] x [0, 1] as a k x k grid of triangles."""
    x, y = np.meshgrid(np.linspace(0, 2, k), np.linspace(0, 1, k))
    v = np.column_stack([x.ravel(), y.ravel(), (0.3 * x + 0.2 * y).ravel()])
    f = []
    for i in range(k - 1):
        for j in range(k - 1):
            a = i * k + j
            f += [[a, a + 1, a + k + 1], [a, a + k + 1, a + k]]
    return np.ascontiguousarray(v), np.array(f, dtype=np.int32)


@pytest.fixture(scope="module")
def cube(tmp_path_factory):
    d = tmp_path_factory.mktemp("cube")
    write_off(d / "cube.off", CUBE_V, CUBE_F)
    return d / "cube.off", *cli_mesh(d, d / "cube.off", "-n", "600", "--seed", "3")


def test_cube_file_and_arrays_give_the_cli_samples(cube):
    path, ref, report = cube
    a = bbn.mesh_sample(path, 600, seed=3)
    b = bbn.mesh_sample(CUBE_V, 600, faces=CUBE_F, seed=3)
    for s in (a, b):
        assert s.positions.shape == (len(ref), 3) and len(s) == len(ref)
        assert np.array_equal(s.positions, ref[:, :3])
        assert np.array_equal(s.normals, ref[:, 3:])
        assert set(s.report) == set(report)
    for k in set(report) - TIMING - {"input", "threads"}:
        assert a.report[k] == report[k], k
    assert b.report["input"] == "<array>" and a.report["input"] == str(path)


def test_cube_samples_lie_on_the_surface_with_unit_normals(cube):
    _, ref, _ = cube
    s = bbn.mesh_sample(CUBE_V, 600, faces=CUBE_F, seed=3)
    p, n = s.positions, s.normals
    # Inside the cube and on one of its faces: some coordinate is 0 or 1.
    assert np.all(p >= -ON_SURFACE) and np.all(p <= 1 + ON_SURFACE)
    assert np.max(np.min(np.abs(np.minimum(p, 1 - p)), axis=1)) < ON_SURFACE
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-12)
    # Away from the edges (the smoothing blends the normals there), the face's outward normal.
    d = np.sort(np.abs(np.minimum(p, 1 - p)), axis=1)  # d[:, 0] ~ 0 (the face), d[:, 1]: to an edge
    inner = d[:, 1] > 0.2
    assert inner.sum() > 50
    face = np.zeros_like(p)
    axis = np.argmin(np.abs(np.minimum(p, 1 - p)), axis=1)
    face[np.arange(len(p)), axis] = np.where(p[np.arange(len(p)), axis] > 0.5, 1.0, -1.0)
    assert np.min(np.sum(n[inner] * face[inner], axis=1)) > 0.99


def test_plane_as_arrays_is_the_cli_plane_and_on_it(tmp_path):
    v, f = plane()
    write_off(tmp_path / "plane.off", v, f)
    ref, _ = cli_mesh(tmp_path, tmp_path / "plane.off", "-n", "400", "--sigma-v", "inf")
    s = bbn.mesh_sample(v, 400, faces=f, sigma_v=float("inf"), threads=1)
    assert np.array_equal(s.positions, ref[:, :3])
    p, n = s.positions, s.normals
    assert np.max(np.abs(p[:, 2] - 0.3 * p[:, 0] - 0.2 * p[:, 1])) < 3 * ON_SURFACE
    expected = np.array([-0.3, -0.2, 1.0]) / np.linalg.norm([-0.3, -0.2, 1.0])
    assert np.min(np.abs(n @ expected)) > 1 - 1e-9
    assert s.report["threads"] == 1


def test_cloud_arrays_give_the_cli_samples_of_the_same_xyz(tmp_path):
    rng = np.random.default_rng(5)
    xy = rng.random((6000, 2)) * [2, 1]
    pts = np.column_stack([xy, 0.3 * xy[:, 0] + 0.2 * xy[:, 1]])
    np.savetxt(tmp_path / "cloud.xyz", pts, fmt="%.17g")
    ref, report = cli_mesh(tmp_path, tmp_path / "cloud.xyz", "-n", "300")
    s = bbn.cloud_sample(pts, 300)
    assert np.array_equal(s.positions, ref[:, :3])
    assert np.array_equal(s.normals, ref[:, 3:])
    assert set(s.report) == set(report) and s.report["normals_estimated"]
    p = s.positions
    assert np.max(np.abs(p[:, 2] - 0.3 * p[:, 0] - 0.2 * p[:, 1])) < 3 * ON_SURFACE
    # Given normals: kept (normalised), so every sample's normal is the plane's.
    normal = np.tile([-0.3, -0.2, 1.0], (len(pts), 1))
    g = bbn.cloud_sample(pts, 300, normals=normal)
    assert not g.report["normals_estimated"]
    assert np.allclose(g.normals, normal[0] / np.linalg.norm(normal[0]), atol=1e-12)


def test_reconstruct_interpolates_the_samples():
    s = bbn.mesh_sample(CUBE_V, 400, faces=CUBE_F)
    v, f = s.reconstruct()
    assert np.array_equal(v, s.positions)
    assert f.dtype == np.int64 and f.shape[1] == 3 and len(f) > len(v)
    assert f.min() >= 0 and f.max() < len(v)
    assert "400 samples" in repr(s)
