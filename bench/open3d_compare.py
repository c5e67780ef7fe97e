#!/usr/bin/python3
"""Open3D's Poisson disk sampling of a mesh against bbn mesh, same mesh, same N
(docs/BENCHMARKS.md, "Surfaces (issue 12)").

Open3D 0.16 (Debian's python3-open3d; run with /usr/bin/python3): TriangleMesh.
sample_points_poisson_disk(N, init_factor=5) — Yuksel's sample elimination over 5·N uniform
points. Timed: that call alone (the mesh already read), RUNS times; the points of the last run are
written as PLY (x y z nx ny nz) and measured by `bbn analyze --area A` (A = the mesh's area, so ρ
is over the same d_max = √(2A/(√3 N)) as bbn's rho_spatial). bbn mesh is run on the same file
with the same N, --sigma-v inf (the spatial case, what Open3D does) and 9 (bilateral), and its
report's seconds and ρ are printed beside.

Usage: /usr/bin/python3 bench/open3d_compare.py MESH N [N ...] [--runs 5] [--bbn PATH]
       [--threads T] [--out DIR]
"""
import argparse
import json
import os
import subprocess
import time

import numpy as np
import open3d as o3d


def analyze(bbn, ply, area):
    rep = subprocess.run(
        [bbn, "analyze", ply, "--area", repr(area), "--sigma-v", "inf", "--report", "-"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(rep)


def find_rho(report):
    """The spatial ρ wherever `bbn analyze` puts it (first key named rho*)."""
    if isinstance(report, dict):
        for k in ("rho_spatial", "rho"):
            if k in report and isinstance(report[k], (int, float)):
                return report[k]
        for v in report.values():
            r = find_rho(v)
            if r is not None:
                return r
    if isinstance(report, list):
        for v in report:
            r = find_rho(v)
            if r is not None:
                return r
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("n", type=int, nargs="+")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--bbn", default="/tmp/bbn-exp/bbn")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="/tmp/o3d-compare")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    t = time.perf_counter()
    mesh = o3d.io.read_triangle_mesh(a.mesh)
    load = time.perf_counter() - t
    area = mesh.get_surface_area()
    ntri = len(mesh.triangles)
    print(f"# {a.mesh}: {ntri} triangles, area {area:.6g}; Open3D read {load:.3f} s")
    mesh.compute_vertex_normals()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

    name = os.path.splitext(os.path.basename(a.mesh))[0]
    print("| sampler | N | seconds (min, median of runs) | samples/s (at the min) | ρ spatial |")
    print("|---|---|---|---|---|")
    for n in a.n:
        times = []
        for _ in range(a.runs):
            t = time.perf_counter()
            pcd = mesh.sample_points_poisson_disk(n, init_factor=5)
            times.append(time.perf_counter() - t)
        ply = f"{a.out}/{name}_o3d_{n}.ply"
        p = np.asarray(pcd.points, dtype="<f8")
        nn = np.asarray(pcd.normals, dtype="<f8")
        with open(ply, "wb") as out:
            out.write(
                (
                    "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(p)
                    + "".join(f"property double {c}\n" for c in ("x", "y", "z", "nx", "ny", "nz"))
                    + "end_header\n"
                ).encode()
            )
            out.write(np.hstack([p, nn]).astype("<f8").tobytes())
        rho = find_rho(analyze(a.bbn, ply, area))
        tmin, tmed = min(times), float(np.median(times))
        print(
            f"| Open3D sample_points_poisson_disk(init_factor=5) | {n:,} | {tmin:.3f}, {tmed:.3f}"
            f" | {n / tmin:,.0f} | {rho:.3f} |",
            flush=True,
        )
        for sv in ("inf", "9"):
            secs, rep = [], None
            for _ in range(a.runs):
                out = f"{a.out}/{name}_bbn_{sv}_{n}.ply"
                t = time.perf_counter()
                r = subprocess.run(
                    [a.bbn, "mesh", a.mesh, "-n", str(n), "--sigma-v", sv, "-o", out,
                     "--threads", str(a.threads), "--report", "-"],
                    check=True, capture_output=True, text=True,
                )
                secs.append(time.perf_counter() - t)
                rep = json.loads(r.stdout)
            # bbn's own ρ from its report, and the same PLY through bbn analyze (a cross-check).
            rho_a = find_rho(analyze(a.bbn, out, area))
            smin, smed = min(secs), float(np.median(secs))
            print(
                f"| bbn mesh --sigma-v {sv} --threads {a.threads} (end to end) | {n:,} | {smin:.3f},"
                f" {smed:.3f} | {n / smin:,.0f} | {rep['rho_spatial']:.3f} (analyze: {rho_a:.3f})"
                + (f", bilateral {rep['rho']:.3f}" if sv != "inf" else "")
                + " |",
                flush=True,
            )


if __name__ == "__main__":
    main()
