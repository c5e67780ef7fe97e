"""bbn: bilateral blue noise sampling (Chen, Ge, Wei et al., ACM TOG 32(6), SIGGRAPH Asia 2013).

The distance between two samples measures both their positions p and their features v,
d(s, s') = sqrt(|dp|^2 / sigma_p^2 + |dv|^2 / sigma_v^2), so that samples are blue noise where
the features are smooth and gather along their edges. NumPy arrays in and out; the work runs in
C++ with the GIL released. Bad input raises ValueError (TypeError for a wrong dtype) with the
message the bbn command line prints.
"""
from ._bbn import *  # noqa: F401,F403
from ._bbn import __version__  # noqa: F401
