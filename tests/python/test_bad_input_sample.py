"""Bad input to bbn.sample and the analysis functions: each raises the right exception with a
clear message (the CLI's where it applies), and the interpreter survives (checked in a child
interpreter too, whose exit status would show a crash)."""
import math
import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import bbn

CAMERA = pathlib.Path(os.environ["BBN_SOURCE_DIR"]) / "data" / "camera.png"
P = np.random.default_rng(0).random((100, 2))
WITH_NAN = P.copy()
WITH_NAN[3, 1] = np.nan

# (call, exception, message pattern)
CASES = {
    "float32 points": (lambda: bbn.rho(P.astype(np.float32)), TypeError,
                       r"points must be float64, got float32"),
    "int points": (lambda: bbn.spectrum((P * 10).astype(int)), TypeError,
                   r"points must be float64, got int64"),
    "(N, 3) for (N, 2)": (lambda: bbn.spectrum(np.zeros((10, 3))), ValueError,
                          r"points must have shape \(N, 2\), got \(10, 3\)"),
    "NaN": (lambda: bbn.rho(WITH_NAN), ValueError, r"points\[3, 1\] is nan"),
    "reversed columns": (lambda: bbn.dda(P[:, ::-1]), ValueError, r"not C-contiguous"),
    "transpose": (lambda: bbn.rho(np.ascontiguousarray(P.T).T), ValueError, r"not C-contiguous"),
    "a list": (lambda: bbn.rho([[0.0, 0.0], [1.0, 1.0]]), TypeError, r"NumPy array, got list"),
    "one point": (lambda: bbn.rho(P[:1].copy()), ValueError, r"at least 2"),
    "n=0": (lambda: bbn.sample(0), ValueError, r"^n must be a positive sample count, got 0$"),
    "n=-5": (lambda: bbn.sample(-5), ValueError, r"^n must be a positive sample count, got -5$"),
    "n float": (lambda: bbn.sample(10.0), TypeError, r"n must be an int"),
    "no n": (lambda: bbn.sample(), ValueError, r"n is required"),
    "too many": (lambda: bbn.sample(10**9), ValueError, r"n 1000000000 would need about"),
    "sigma_v=-1": (lambda: bbn.sample(10, sigma_v=-1), ValueError,
                   r"sigma_v must be a positive number or math.inf, got -1"),
    "sigma_v NaN": (lambda: bbn.sample(10, sigma_v=math.nan), ValueError, r"sigma_v must be"),
    "sigma_v text": (lambda: bbn.sample(10, sigma_v="nine"), ValueError, r"got 'nine'"),
    "unknown domain": (lambda: bbn.sample(10, domain="sphere"), ValueError,
                       r"unknown domain 'sphere'"),
    "missing image path": (lambda: bbn.sample(10, domain=pathlib.Path("/no/such.png")),
                           ValueError, r"cannot open image '/no/such.png'"),
    "missing image:PATH": (lambda: bbn.sample(10, domain="image:/no/such.png"), ValueError,
                           r"cannot open image"),
    "image with NaN": (lambda: bbn.sample(10, domain=np.full((32, 32), np.nan)), ValueError,
                       r"domain\[0, 0\] is nan"),
    "image above 1": (lambda: bbn.sample(10, domain=np.full((32, 32), 2.0)), ValueError,
                      r"values in \[0, 1\]"),
    "int64 image": (lambda: bbn.sample(10, domain=np.zeros((32, 32), dtype=np.int64)),
                    TypeError, r"uint8, uint16, float32 or float64"),
    "RGBA image": (lambda: bbn.sample(10, domain=np.zeros((32, 32, 4), np.uint8)), ValueError,
                   r"shape \(H, W\) or \(H, W, 3\)"),
    "grey on a torus": (lambda: bbn.sample(10, domain="torus", feature="grey"), ValueError,
                        r"needs an image domain"),
    "unknown feature": (lambda: bbn.sample(10, feature="wave"), ValueError,
                        r"unknown feature 'wave'"),
    "seed -1": (lambda: bbn.sample(10, seed=-1), ValueError, r"seed must be a whole number"),
    "seed 2**64": (lambda: bbn.sample(10, seed=2**64), ValueError, r"seed must be"),
    "unknown conflict": (lambda: bbn.sample(10, conflict="avg"), ValueError,
                         r"unknown conflict rule 'avg'"),
    "conflict without importance": (lambda: bbn.sample(10, conflict="min"), ValueError,
                                    r"conflict has no effect without importance"),
    "iterations without relax": (lambda: bbn.sample(10, iterations=5), ValueError,
                                 r"iterations has no effect without relax"),
    "unknown relax": (lambda: bbn.sample(10, relax="newton"), ValueError,
                      r"unknown relaxation 'newton'"),
    "darkness on a square": (lambda: bbn.sample(10, importance="darkness"), ValueError,
                             r"needs an image domain"),
    "importance off the grid": (lambda: bbn.sample(10, domain=CAMERA,
                                                   importance=np.zeros((3, 3))),
                                ValueError, r"is 3×3, the domain's grid 512×512"),
    "threads -2": (lambda: bbn.sample(10, threads=-2), ValueError, r"threads must be"),
    "maximal with n": (lambda: bbn.sample(10, maximal=True), ValueError,
                       r"maximal makes n an output"),
    "maximal alone": (lambda: bbn.sample(maximal=True), ValueError, r"maximal needs radius"),
    "radius -1": (lambda: bbn.sample(10, radius=-1), ValueError, r"radius must be positive|"
                  r"radius must be a positive"),
    "rho_target 0.99": (lambda: bbn.sample(10, rho_target=0.99), ValueError,
                        r"rho_target must be in \[0.05, 0.95\]"),
    "features of the wrong width": (lambda: bbn.rho(P, np.zeros((100, 2)), sigma_v=9,
                                                    domain="square", feature="step"),
                                    ValueError, r"has 2 feature columns but the domain"),
    "features of the wrong length": (lambda: bbn.rho(P, np.zeros((50, 1))), ValueError,
                                     r"features has 50 rows"),
    "surface rho at a finite sigma_v without lifted_area": (
        lambda: bbn.rho(np.random.default_rng(0).random((10, 3)), sigma_v=9), ValueError,
        r"needs its lifted area"),
    "surface rho without normals": (
        lambda: bbn.rho(np.random.default_rng(0).random((10, 3)), sigma_v=9, lifted_area=1.0),
        ValueError, r"has no normals"),
    "lifted_area for planar points": (lambda: bbn.rho(P, lifted_area=1.0), ValueError,
                                      r"lifted_area has no effect for planar points"),
    "unknown anisotropy": (lambda: bbn.sample(10, anisotropy="wobbly"), ValueError,
                           r"anisotropy"),
    "anisotropy_ratio without structure": (lambda: bbn.sample(10, anisotropy_ratio=2),
                                           ValueError, r"anisotropy_ratio has no effect"),
    "sigma_v_map at sigma_v inf": (lambda: bbn.sample(10, sigma_v_map="constant:2",
                                                      sigma_v=math.inf),
                                   ValueError, r"sigma_v_map needs a finite sigma_v"),
    "sigma_v_map with relax": (lambda: bbn.sample(10, sigma_v_map="constant:2", relax="lloyd"),
                               ValueError, r"does not work with relax"),
    "odd frequencies": (lambda: bbn.spectrum(P, frequencies=7), ValueError, r"even count"),
    "too few frequencies": (lambda: bbn.spectrum(P, frequencies=2), ValueError, r"from 4"),
    "unknown spectrum method": (lambda: bbn.spectrum(P, method="fast"), ValueError,
                                r"unknown spectrum method 'fast'"),
    "unknown DDA variant": (lambda: bbn.dda(P, variant="x"), ValueError,
                            r"unknown DDA variant 'x'"),
    "bilateral DDA at sigma_v inf": (lambda: bbn.dda(P, variant="bilateral"), ValueError,
                                     r"needs a finite"),
    "to_csv to .txt": (lambda: bbn.SampleSet(P).to_csv("/tmp/bbn-pysample-x.txt"), ValueError,
                       r"this output is CSV"),
    "to_csv in a missing folder": (lambda: bbn.SampleSet(P).to_csv("/no/such/dir/x.csv"),
                                   ValueError, r"does not exist"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_raises(name):
    call, exc, pattern = CASES[name]
    with pytest.raises(exc, match=pattern):
        call()


def test_the_interpreter_survives():
    """Every bad call in a child interpreter, then a good one: exit status 0 (a crash would be a
    signal)."""
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        import test_bad_input_sample as t
        for name, (call, exc, _) in t.CASES.items():
            try:
                call()
            except exc:
                pass
        import bbn
        assert len(bbn.sample(100, domain="torus")) == 100
        print("alive")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "alive"
