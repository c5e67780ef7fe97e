"""Bad input to bbn.stipple, bbn.mesh_sample and bbn.cloud_sample: the right exception (TypeError
for a wrong type or dtype, ValueError for everything else) with a message that names the argument
and the fix, raised before any work and never a crash."""
import re

import numpy as np
import pytest

import bbn

GREY = np.full((64, 64), 128, np.uint8)
V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)  # a tetrahedron
F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def stipple(**kw):
    image = kw.pop("image", GREY)
    return lambda: bbn.stipple(image, kw.pop("n", 100), **kw)


def mesh(v=V, n=100, **kw):
    return lambda: bbn.mesh_sample(v, n, **({"faces": F} | kw))


STIPPLE = [
    (stipple(n=0), ValueError, "n must be a positive sample count, got 0"),
    (stipple(n=-5), ValueError, "n must be a positive sample count, got -5"),
    (stipple(n=10**12), ValueError, "--max-samples"),
    (stipple(image=GREY.astype(np.int64)), TypeError, "image must be uint8, uint16, float32 or "
                                                       "float64"),
    (stipple(image=GREY.tolist()), TypeError, "image must be a NumPy array"),
    (stipple(image=np.zeros((4, 4, 2), np.uint8)), ValueError, r"shape \(H, W\) or \(H, W, 3\)"),
    (stipple(image=np.full((8, 8), np.nan)), ValueError, r"image\[0, 0\] is nan"),
    (stipple(image=np.full((8, 8), 1.5)), ValueError, r"values in \[0, 1\]"),
    (stipple(image=np.zeros((64, 128), np.uint8)[:, ::2]), ValueError, "not C-contiguous"),
    (stipple(image=np.zeros((1, 1), np.uint8)), ValueError, "at least 2×2 pixels"),
    (stipple(image=np.full((16, 16), 255, np.uint8)), ValueError, "the image is white"),
    (stipple(image="/nonexistent/camera.png"), ValueError, "cannot open image"),
    (stipple(metric="nope"), ValueError, "unknown stippling metric 'nope'"),
    (stipple(sigma_v=-1), ValueError, "sigma_v must be a positive number"),
    (stipple(sigma_v=[1]), TypeError, "sigma_v must be a number"),
    (stipple(seed=-1), ValueError, "seed must be a whole number"),
    (stipple(seed=2**64), ValueError, "seed must be a whole number"),
    (stipple(seed=1.5), TypeError, "seed must be an int"),
    (stipple(gamma=0), ValueError, "--gamma must be positive"),
    (stipple(levels=(0.9, 0.1)), ValueError, "BLACK < WHITE"),
    (stipple(rho_target=0.9), ValueError, r"--rho-target must be in \[0.3, 0.8\]"),
    (stipple(max_radius_ratio=0.5), ValueError, "--max-radius-ratio must be in"),
    (stipple(dots="huge"), ValueError, "huge"),
    (stipple(threads=-1), ValueError, "--threads must be >= 0"),
]

SURFACE = [
    (mesh(n=0), ValueError, "n must be a positive sample count, got 0"),
    (lambda: bbn.mesh_sample(V, 100), ValueError, r"give its triangles as faces=\(F, 3\)"),
    (mesh(v=V.astype(np.float32)), TypeError, "mesh must be float64, got float32"),
    (mesh(v=V.tolist()), TypeError, "mesh must be a NumPy array"),
    (mesh(v=np.ascontiguousarray(V[:, :2])), ValueError, r"mesh must have shape \(N, 3\)"),
    (mesh(v=np.where(V == 1, np.nan, V)), ValueError, r"mesh\[1, 0\] is nan"),
    (mesh(v=np.asfortranarray(V)), ValueError, "not C-contiguous"),
    (mesh(v=np.zeros((0, 3))), ValueError, "mesh has 0 rows"),
    (mesh(faces=F + 1), ValueError, r"faces\[1, 2\] is 4: a vertex index must be in \[0, 4\)"),
    (mesh(faces=F - 1), ValueError, r"faces\[0, 0\] is -1"),
    (mesh(faces=F.astype(float)), TypeError, "faces must be an integer array"),
    (mesh(faces=np.ascontiguousarray(F[:, :2])), ValueError, r"faces must have shape \(F, 3\)"),
    (mesh(faces=np.zeros((0, 3), np.int64)), ValueError, "faces is empty"),
    (mesh(faces=np.array([[0, 0, 1], [1, 1, 2]])), ValueError, "all 2 faces are degenerate"),
    (mesh(v=np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), faces=np.array([[0, 1, 2]])),
     ValueError, "all 1 faces are degenerate"),
    (lambda: bbn.mesh_sample("/nonexistent/cube.off", 100), ValueError,
     "cannot open geometry file"),
    (lambda: bbn.mesh_sample("/nonexistent/cube.off", 100, faces=F), ValueError,
     "faces goes with a vertex array"),
    (mesh(method="darts"), ValueError, "unknown method 'darts'"),
    (mesh(iterations=0), ValueError, "--iterations must be at least 1"),
    (mesh(rho_target=2.0), ValueError, r"rho_target must be in \[0.05, 0.95\]"),
    (mesh(sigma_v="x"), ValueError, "sigma_v must be a positive number"),
    (lambda: bbn.cloud_sample(V, 100, normals=np.ascontiguousarray(V[:2])), ValueError,
     "normals has 2 rows but points has 4"),
    (lambda: bbn.cloud_sample(V, 100, normals=np.zeros((4, 3))), ValueError,
     "vertex 0 has a zero-length normal"),
    (lambda: bbn.cloud_sample(np.where(V == 1, np.inf, V), 100), ValueError,
     r"points\[1, 0\] is inf"),
    (lambda: bbn.cloud_sample(V, 100, normals=V), ValueError, "has a zero-length normal"),
    (lambda: bbn.cloud_sample(V, 100), ValueError, "the point cloud has 4 points"),
]


@pytest.mark.parametrize("call,error,message", STIPPLE + SURFACE)
def test_bad_input_raises_a_clear_error(call, error, message):
    with pytest.raises(error) as e:
        call()
    assert type(e.value) is error  # not a subclass standing in for another failure
    assert re.search(message, str(e.value)), str(e.value)


def test_bad_render_and_save_arguments(tmp_path):
    s = bbn.stipple(GREY, 100)
    with pytest.raises(ValueError, match=r"scale must be in \(0, 16\], got 0"):
        s.render(scale=0)
    with pytest.raises(ValueError, match="over max_pixels"):
        bbn.stipple(GREY, 100, max_pixels=4096).render(scale=2)
    with pytest.raises(ValueError, match="writes SVG or PNG"):
        s.save(tmp_path / "dots.txt")
    with pytest.raises(ValueError, match="does not exist"):
        s.save(tmp_path / "missing" / "dots.svg")
    assert not (tmp_path / "dots.txt").exists()


def test_save_never_writes_over_the_input(tmp_path):
    from PIL import Image

    path = tmp_path / "grey.png"
    Image.fromarray(GREY).save(path)
    before = path.read_bytes()
    s = bbn.stipple(path, 100)
    with pytest.raises(ValueError, match="grey.png") as e:
        s.save(path)
    print(e.value)
    assert path.read_bytes() == before
    s.save(tmp_path / "dots.png")  # another file: fine
