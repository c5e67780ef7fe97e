"""Type stubs of bbn._bbn (the C++ extension; see python/src/). Re-exported by bbn."""
from __future__ import annotations

import os
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

# ---- sampling (python/src/sample.cpp) -------------------------------------------------------



# ---- analysis (python/src/analysis.cpp) -----------------------------------------------------



# ---- stippling (python/src/stipple.cpp) -----------------------------------------------------



# ---- surfaces (python/src/surface.cpp) ------------------------------------------------------



