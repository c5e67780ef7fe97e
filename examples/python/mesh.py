"""Bilateral blue noise on a mesh with bbn: the unit cube built in NumPy (8 x 8 quads a face),
sampled with bbn.mesh_sample at σv = 9 (samples gather along the edges and corners, where the
smoothed normal turns) and at σv = inf (plain blue noise), shown as 3-D scatters coloured by the
sample normals.

    /usr/bin/python3 examples/python/mesh.py [OUTDIR] [N]

writes OUTDIR/mesh_figure.png (OUTDIR defaults to out/examples, N to 4000).
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bbn  # noqa: E402


def cube(k=8):
    """The unit cube's surface as a k x k grid of quads per face, split into triangles."""
    verts, faces = [], []
    t = np.linspace(0, 1, k + 1)
    u, v = np.meshgrid(t, t)
    u, v = u.ravel(), v.ravel()
    for axis in range(3):
        for side in (0.0, 1.0):
            p = np.zeros((len(u), 3))
            p[:, axis] = side
            p[:, (axis + 1) % 3] = u
            p[:, (axis + 2) % 3] = v
            base = sum(len(x) for x in verts)
            verts.append(p)
            for i in range(k):
                for j in range(k):
                    a = base + i * (k + 1) + j
                    q = [a, a + 1, a + k + 2, a + k + 1]
                    tri = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    if side == 0.0:  # wound outwards
                        tri = [t_[::-1] for t_ in tri]
                    faces += tri
    # The grids share their border vertices: merge them so the mesh is closed.
    v = np.concatenate(verts)
    unique, index = np.unique(np.round(v, 12), axis=0, return_inverse=True)
    return np.ascontiguousarray(unique), np.asarray(index.ravel()[np.array(faces)], dtype=np.int64)


def main(outdir="out/examples", n=4000):
    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    v, f = cube()
    fig = plt.figure(figsize=(12, 6))
    for i, sigma_v in enumerate((9.0, float("inf"))):
        s = bbn.mesh_sample(v, n, faces=f, sigma_v=sigma_v, seed=1)
        p, nrm = s.positions, s.normals
        print(f"{s!r}, sigma_v {sigma_v}: rho {s.report['rho']:.3f}")
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        # Matplotlib draws no occlusion: show the samples whose normal faces the viewer.
        elev, azim = np.radians(25), np.radians(35)
        eye = np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
        front = nrm @ eye > 0
        ax.scatter(*p[front].T, s=3, c=(nrm[front] + 1) / 2, depthshade=False)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=25, azim=35)
        ax.set_title(f"bbn.mesh_sample, σv = {sigma_v:g}: {len(s)} samples\n"
                     f"({front.sum()} facing the viewer; colour: the unit normal)")
        ax.set_axis_off()
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.9, wspace=0)
    fig.savefig(out / "mesh_figure.png", dpi=100)
    plt.close(fig)
    return s


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/examples",
         int(sys.argv[2]) if len(sys.argv) > 2 else 4000)
