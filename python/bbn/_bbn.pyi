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

class Stippling:
    """A stippling (bbn.stipple): dots, sizes, colours, the CLI's SVG, PNG raster and report."""

    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(N, 2): the dot centres in pixels (x right, y down)."""
    @property
    def sizes(self) -> npt.NDArray[np.float64]:
        """(N,): the dot radii in pixels."""
    @property
    def colors(self) -> Optional[npt.NDArray[np.float64]]:
        """(N, 3) RGB in [0, 1] with color=True, else None."""
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def report(self) -> dict[str, Any]:
        """The keys of `bbn stipple --report`."""
    @property
    def measures(self) -> dict[str, Any]:
        """The report's tone, edge and overlap measures."""
    def svg(self) -> str:
        """The SVG `bbn stipple` writes, byte for byte."""
    def render(self, *, scale: float = 1.0) -> npt.NDArray[np.float32]:
        """The PNG's raster: (H, W) or (H, W, 3) float32 in [0, 1] at scale x the image."""
    def save(self, path: Union[str, os.PathLike[str]], *, scale: float = 1.0) -> None:
        """Writes the SVG (.svg) or the PNG (.png) through the CLI's output layer."""
    def __len__(self) -> int: ...

def stipple(
    image: Union[str, os.PathLike[str], npt.NDArray[Any]],
    n: int = 20000,
    *,
    metric: Literal["bilateral", "adaptive", "mean-conflict", "min-conflict"] = "bilateral",
    sigma_v: Union[float, str] = 9.0,
    seed: int = 1,
    dots: Literal["variable", "uniform"] = "variable",
    size_rule: Literal["density", "fit", "jacobian"] = "density",
    max_size_ratio: float = 4.0,
    color: bool = False,
    feature: Literal["grey", "rgb"] = "grey",
    conflict: Literal["mean", "min", "max"] = "mean",
    max_radius_ratio: float = 8.0,
    rho_target: float = 0.72,
    maximal: bool = False,
    gamma: float = 1.0,
    invert: bool = False,
    levels: Optional[tuple[float, float]] = None,
    auto_levels: float = 0.0,
    white_cutoff: float = 1.0,
    tone_sigma: float = 0.0,
    max_pixels: float = 100e6,
    threads: Optional[int] = None,
) -> Stippling:
    """Stipples an image (`bbn stipple`): n dots whose density follows its darkness."""




# ---- surfaces (python/src/surface.cpp) ------------------------------------------------------

class SurfaceSamples:
    """Samples on a surface (bbn.mesh_sample, bbn.cloud_sample)."""

    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(N, 3): the samples in the input's coordinates."""
    @property
    def normals(self) -> npt.NDArray[np.float64]:
        """(N, 3): unit normals."""
    @property
    def report(self) -> dict[str, Any]:
        """The keys of `bbn mesh --report` (without --evaluate)."""
    def reconstruct(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
        """(vertices (V, 3), faces (F, 3)): `bbn mesh --reconstruct`."""
    def __len__(self) -> int: ...

_SurfaceMethod = Literal["dart", "ccvt", "lloyd", "oztireli-subsample", "oztireli-ascent"]

def mesh_sample(
    mesh: Union[str, os.PathLike[str], npt.NDArray[np.float64]],
    n: int = 20000,
    *,
    faces: Optional[npt.NDArray[np.integer[Any]]] = None,
    sigma_v: Union[float, str] = 9.0,
    seed: int = 1,
    method: _SurfaceMethod = "dart",
    rho_target: Optional[float] = None,
    iterations: int = 10,
    dense_points: int = 0,
    kernel_scale: float = 0.5,
    normal_scale: float = 1.0,
    refine: float = 1.0,
    threads: Optional[int] = None,
) -> SurfaceSamples:
    """Bilateral blue noise on a mesh (`bbn mesh`): a file, or (V, 3) vertices with faces."""

def cloud_sample(
    points: Union[str, os.PathLike[str], npt.NDArray[np.float64]],
    n: int = 20000,
    *,
    normals: Optional[npt.NDArray[np.float64]] = None,
    sigma_v: Union[float, str] = 9.0,
    seed: int = 1,
    method: _SurfaceMethod = "dart",
    rho_target: Optional[float] = None,
    iterations: int = 10,
    dense_points: int = 0,
    kernel_scale: float = 0.5,
    normal_scale: float = 1.0,
    refine: float = 1.0,
    threads: Optional[int] = None,
) -> SurfaceSamples:
    """Bilateral blue noise on a point cloud (`bbn mesh` on .xyz/.pwn/.ply); normals estimated when None."""



