#!/usr/bin/python3
"""Inputs of the surface benchmarks (docs/BENCHMARKS.md, "Surfaces (issue 12)"), written to DIR:

  cube92.off        the surface of [0,1]^3, 92x92 quads a face: 101,568 triangles (as bbn's
                    analytic cube: two triangles a quad, outward)
  bunny4.off        CGAL's bunny00.off (75,408 triangles) split 1-to-4 at edge midpoints: 301,632
  sphere1m.pwn      10^6 points uniform on the unit sphere with their exact normals, `x y z nx ny nz`
  sphere1m.ply      the same as binary little-endian PLY (doubles)

Usage: /usr/bin/python3 bench/surface_inputs.py DIR [path/to/bunny00.off]
Needs numpy (Debian's python3-numpy); Open3D is not needed here.
"""
import sys

import numpy as np


def write_off(path, v, f):
    with open(path, "w") as out:
        out.write(f"OFF\n{len(v)} {len(f)} 0\n")
        np.savetxt(out, v, fmt="%.17g")
        np.savetxt(out, np.hstack([np.full((len(f), 1), 3), f]), fmt="%d")


def read_off(path):
    with open(path) as inp:
        tokens = inp.read().split()
    assert tokens[0] == "OFF"
    nv, nf = int(tokens[1]), int(tokens[2])
    v = np.array(tokens[4 : 4 + 3 * nv], dtype=float).reshape(nv, 3)
    f = np.array(tokens[4 + 3 * nv : 4 + 3 * nv + 4 * nf], dtype=np.int64).reshape(nf, 4)
    assert (f[:, 0] == 3).all(), "triangles only"
    return v, f[:, 1:]


def cube(res):
    """Six faces of res x res quads; vertices not shared between faces (as in a soup)."""
    verts, faces = [], []
    t = np.linspace(0.0, 1.0, res + 1)
    a, b = np.meshgrid(t, t, indexing="ij")
    a, b = a.ravel(), b.ravel()
    for axis in range(3):
        for side in (0.0, 1.0):
            p = np.zeros((len(a), 3))
            u, w = (axis + 1) % 3, (axis + 2) % 3
            p[:, axis], p[:, u], p[:, w] = side, a, b
            base = sum(len(x) for x in verts)
            i, j = np.meshgrid(np.arange(res), np.arange(res), indexing="ij")
            q = (i * (res + 1) + j).ravel() + base
            q1, q2, q3 = q + (res + 1), q + (res + 1) + 1, q + 1
            t1, t2 = np.stack([q, q1, q2], 1), np.stack([q, q2, q3], 1)
            if side == 0.0:  # outward: flip the winding on the low side
                t1, t2 = t1[:, [0, 2, 1]], t2[:, [0, 2, 1]]
            verts.append(p)
            faces += [t1, t2]
    return np.vstack(verts), np.vstack(faces)


def subdivide(v, f):
    """1-to-4 split at edge midpoints, midpoints shared between the two faces of an edge."""
    edges = np.sort(np.vstack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(edges, axis=0, return_inverse=True)
    inv = inv.ravel()
    mid = len(v) + inv.reshape(3, len(f)).T  # per face: midpoints of edges 01, 12, 20
    v2 = np.vstack([v, 0.5 * (v[uniq[:, 0]] + v[uniq[:, 1]])])
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    m01, m12, m20 = mid[:, 0], mid[:, 1], mid[:, 2]
    f2 = np.vstack(
        [
            np.stack([a, m01, m20], 1),
            np.stack([m01, b, m12], 1),
            np.stack([m20, m12, c], 1),
            np.stack([m01, m12, m20], 1),
        ]
    )
    return v2, f2


def sphere(n, seed=12):
    g = np.random.default_rng(seed).standard_normal((n, 3))
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def main():
    out = sys.argv[1]
    v, f = cube(92)
    write_off(f"{out}/cube92.off", v, f)
    print(f"cube92.off: {len(f)} triangles")
    if len(sys.argv) > 2:
        v, f = subdivide(*read_off(sys.argv[2]))
        write_off(f"{out}/bunny4.off", v, f)
        print(f"bunny4.off: {len(f)} triangles")
    p = sphere(1000000)
    pn = np.hstack([p, p])
    np.savetxt(f"{out}/sphere1m.pwn", pn, fmt="%.9g")
    with open(f"{out}/sphere1m.ply", "wb") as ply:
        ply.write(
            (
                "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(p)
                + "".join(f"property double {c}\n" for c in ("x", "y", "z", "nx", "ny", "nz"))
                + "end_header\n"
            ).encode()
        )
        ply.write(pn.astype("<f8").tobytes())
    print("sphere1m.pwn, sphere1m.ply: 1,000,000 points with normals")


if __name__ == "__main__":
    main()
