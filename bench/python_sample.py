"""Python overhead (issue 17): bbn.sample(10**6, domain="torus", sigma_v=inf) against the CLI.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_sample.py [BUILD] [RUNS] [N]

Alternates RUNS (default 3) runs of each, the same options and seed:
  CLI     `BUILD/bbn sample --domain torus -n N --sigma-v inf -o /dev/null --report r.json`
  Python  bbn.sample(N, domain="torus", sigma_v=math.inf) in this process (module imported once)
and prints, per side, the range of the report's `seconds` (the sampling itself, timed inside
throw_darts the same way for both) and of the wall-clock time (the whole process for the CLI:
start, sampling, report, CSV to /dev/null; the whole call for Python: argument checks, sampling,
report, the arrays), and the ratios of the medians. The issue's target: Python within 10 % of the
CLI's sampling time.
"""
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

build = sys.argv[1] if len(sys.argv) > 1 else "build"
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
n = int(sys.argv[3]) if len(sys.argv) > 3 else 10**6
sys.path.insert(0, os.path.join(build, "python"))
import bbn  # noqa: E402

cli = {"seconds": [], "wall": []}
py = {"seconds": [], "wall": []}
with tempfile.TemporaryDirectory() as tmp:
    report = os.path.join(tmp, "r.json")
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([os.path.join(build, "bbn"), "sample", "--domain", "torus", "-n", str(n),
                        "--sigma-v", "inf", "-o", "/dev/null", "--report", report], check=True)
        cli["wall"].append(time.perf_counter() - t0)
        with open(report) as f:
            cli["seconds"].append(json.load(f)["seconds"])
        t0 = time.perf_counter()
        s = bbn.sample(n, domain="torus", sigma_v=math.inf)
        py["wall"].append(time.perf_counter() - t0)
        py["seconds"].append(s.report["seconds"])
        assert len(s) == n
        del s


def rng(v):
    return f"{min(v) * 1e3:7.1f}-{max(v) * 1e3:7.1f} ms"


print(f"N = {n}, {runs} runs each, threads = all ({os.cpu_count()} cores), "
      f"load {os.getloadavg()[0]:.2f}")
print(f"{'':8}{'sampling (report seconds)':>30}{'wall clock':>26}")
for name, r in (("CLI", cli), ("Python", py)):
    print(f"{name:8}{rng(r['seconds']):>30}{rng(r['wall']):>26}")
for k in ("seconds", "wall"):
    ratio = statistics.median(py[k]) / statistics.median(cli[k])
    print(f"Python / CLI, median {k}: {ratio:.3f}")
