"""Type stubs of bbn._bbn (the C++ extension; see python/src/). Re-exported by bbn."""
from __future__ import annotations

import os
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

# ---- sampling (python/src/sample.cpp) -------------------------------------------------------

_Array = npt.NDArray[np.float64]
_Path = Union[str, "os.PathLike[str]"]

class SampleSet:
    """A set of 2-D samples (what sample() returns; what rho, spectrum and dda take)."""

    def __init__(
        self,
        positions: _Array,
        features: Optional[_Array] = None,
        radius: Optional[_Array] = None,
    ) -> None: ...
    @property
    def positions(self) -> _Array:
        """(N, 2) float64 positions, read-only (unit area, origin top-left, y down)."""
    @property
    def features(self) -> _Array:
        """(N, k) float64 features, read-only (k = 0 without a feature field)."""
    @property
    def radius(self) -> Optional[_Array]:
        """(N,) float64 per-sample conflict radius (adaptive runs), or None."""
    @property
    def report(self) -> dict[str, Any]:
        """The keys of `bbn sample --report` (empty for a set made from arrays)."""
    @property
    def notes(self) -> list[str]:
        """The run's notes and warnings, as the CLI prints them after 'bbn: '."""
    def __len__(self) -> int: ...
    def to_csv(self, path: _Path) -> None:
        """Writes the CSV `bbn sample -o PATH` writes (through the CLI's output layer)."""

def sample(
    n: Optional[int] = None,
    *,
    domain: Union[Literal["square", "torus"], _Path, npt.NDArray[Any]] = "square",
    feature: Optional[Literal["step", "ramp", "circle", "grey", "gray", "rgb", "none"]] = None,
    sigma_v: Union[float, str] = 9.0,
    seed: int = 1,
    importance: Union[None, Literal["darkness", "brightness"], _Path, npt.NDArray[Any]] = None,
    conflict: Literal["mean", "min", "max"] = "mean",
    relax: Optional[Literal["lloyd", "ccvt"]] = None,
    iterations: int = 10,
    threads: Optional[int] = None,
    radius: Optional[float] = None,
    rho_target: float = 0.75,
    max_radius_ratio: float = 8.0,
    maximal: bool = False,
    maximal_target: Optional[int] = None,
    maximal_resolution: float = 0.0625,
    resolution: int = 1024,
    max_samples: float = 2e7,
    anisotropy: Optional[str] = None,
    anisotropy_ratio: float = 4.0,
    sigma_v_map: Optional[str] = None,
) -> SampleSet:
    """Bilateral dart throwing: exactly n samples on a domain (`bbn sample`); the CLI's samples
    for the same options and seed. ValueError for bad input (the CLI's message)."""


# ---- analysis (python/src/analysis.cpp) -----------------------------------------------------

_Points = Union[SampleSet, _Array]
_Domain = Union[Literal["square", "torus"], _Path, npt.NDArray[Any]]

class Spectrum:
    """The mean Fourier power spectrum of point sets (spectrum() returns it)."""

    @property
    def power(self) -> _Array:
        """(F, F) float64, row = fy, column = fx, DC set to 0."""
    @property
    def frequencies(self) -> int: ...
    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) for plt.imshow(power, extent=...)."""
    @property
    def method(self) -> str: ...
    @property
    def sets(self) -> int: ...
    @property
    def points(self) -> int: ...
    @property
    def report(self) -> dict[str, Any]:
        """spectrum_frequencies, spectrum_method, radial_peak_frequency, anisotropy_db_mean."""
    def __array__(self, dtype: Any = None, copy: Any = None) -> _Array: ...

class Dda:
    """A differential domain analysis (dda() returns it)."""

    @property
    def histogram(self) -> _Array:
        """(R, R) float64, mean 1 over the window, row = y."""
    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) in spacings, for plt.imshow(histogram, extent=...)."""
    @property
    def bin(self) -> float: ...
    @property
    def spacing(self) -> float: ...
    @property
    def mean_eigenvalue(self) -> float: ...
    @property
    def pairs(self) -> int: ...
    @property
    def sets(self) -> int: ...
    @property
    def variant(self) -> str: ...
    @property
    def report(self) -> dict[str, Any]:
        """dda_variant, dda_spacing, dda_mean_eigenvalue, dda_pairs, dda_radial_peak_distance,
        dda_anisotropy_db_mean."""
    def __array__(self, dtype: Any = None, copy: Any = None) -> _Array: ...

def rho(
    points: _Points,
    features: Optional[_Array] = None,
    *,
    sigma_v: Union[float, str] = ...,
    domain: _Domain = "torus",
    feature: Optional[str] = None,
    area: Optional[float] = None,
    lifted_area: Optional[float] = None,
    resolution: int = 1024,
    threads: Optional[int] = None,
) -> dict[str, Any]:
    """ρ as `bbn analyze --report` gives it: n, rho, rho_mean_nn, rho_spatial,
    rho_mean_nn_spatial, sigma_v, domain, feature (sigma_v default math.inf). Points (N, 3) with
    normals (N, 3) are surface samples (area default 1; lifted_area for the bilateral ρ)."""

def spectrum(
    points: Union[_Points, Sequence[_Points]],
    *,
    domain: _Domain = "torus",
    feature: Optional[str] = None,
    frequencies: Optional[int] = None,
    method: Literal["auto", "exact", "gridded"] = "auto",
    resolution: int = 1024,
    threads: Optional[int] = None,
) -> Spectrum:
    """The mean power spectrum of one or more point sets (`bbn analyze --spectrum`)."""

def radial(x: Union[Spectrum, Dda]) -> tuple[_Array, _Array, _Array]:
    """(radius, mean, anisotropy_db): the rows of `bbn analyze --radial`."""

def dda(
    points: Union[_Points, Sequence[_Points]],
    features: Optional[_Array] = None,
    *,
    domain: _Domain = "torus",
    feature: Optional[str] = None,
    sigma_v: Union[float, str] = ...,
    variant: Literal["auto", "uniform", "adaptive", "bilateral"] = "auto",
    range: float = 4.0,
    bins: int = 161,
    resolution: int = 1024,
    threads: Optional[int] = None,
) -> Dda:
    """The differential domain analysis of one or more point sets (`bbn analyze --dda`)."""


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


