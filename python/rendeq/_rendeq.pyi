"""Type stubs of the extension module: rendeq's Python API."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
Image = Union["Render", PathLike, npt.ArrayLike]

class Error(Exception):
    """What rendeq reports of a bad scene, setting or file: the command
    line's message, naming the file, line and entry."""

def load(path: PathLike, **defaults: Any) -> "Scene":
    """Reads a scene file: rendeq's TOML, or Mitsuba 3 XML (``.xml``), whose
    ``<default>`` parameters the keywords set, as ``-D name=value`` does."""

class Scene:
    """A scene, read and checked as the command line reads it."""

    @staticmethod
    def from_dict(scene: Dict[str, Any], base: Optional[PathLike] = None) -> "Scene":
        """A scene from a dict of rendeq's TOML schema, checked as strictly
        as a file; relative paths resolve against ``base`` (default: the
        current directory)."""
    @staticmethod
    def from_toml(text: str, base: Optional[PathLike] = None) -> "Scene":
        """A scene from TOML text, checked as a file is."""
    def render(
        self,
        *,
        spp: Optional[int] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        resolution: Optional[Tuple[int, int]] = None,
        max_depth: Optional[int] = None,
        rr_depth: Optional[int] = None,
        sampler: Optional[str] = None,
        strategy: Optional[str] = None,
        integrator: Optional[str] = None,
        layers: Optional[bool] = None,
        samples: Optional[Tuple[int, int]] = None,
        progress: bool = False,
    ) -> "Render":
        """Path-traces the scene; every keyword overrides the scene's
        setting as the ``rendeq render`` flag of the same name does.
        ``sampler``: "independent" | "sobol"; ``strategy``: "mis" | "nee" |
        "bsdf"; ``integrator``: "path" | "simple"; ``samples=(a, b)``:
        sample indices a..b of every pixel. Releases the GIL; Ctrl-C raises
        KeyboardInterrupt."""
    def validate(
        self,
        *,
        spp: int = 64,
        block: int = 16,
        seed: int = 0,
        threads: Optional[int] = None,
        resolution: Optional[Tuple[int, int]] = None,
        integrator: str = "path",
        progress: bool = False,
    ) -> List[Dict[str, Any]]:
        """``rendeq validate SCENE``: the rows of ``--json``."""
    def material(self, name: str, *, samples: int = 1_000_000, seed: int = 0) -> Dict[str, Any]:
        """``rendeq material SCENE NAME``: the report of ``--json``."""
    def raster(
        self,
        *,
        shading: Optional[str] = None,
        model: Optional[str] = None,
        clamp: Optional[bool] = None,
        supersampling: Optional[int] = None,
        resolution: Optional[Tuple[int, int]] = None,
        radiometric: bool = False,
        area_lights: str = "none",
        threads: Optional[int] = None,
        raw: bool = False,
    ) -> npt.NDArray[np.float32]:
        """The rasterizer's image, (H, W, 3) float32. ``shading``: "flat" |
        "gouraud" | "phong"; ``model``: "phong" | "blinn-phong";
        ``area_lights``: "none" | "point"."""
    @property
    def resolution(self) -> Tuple[int, int]:
        """Image width and height in pixels."""
    @property
    def settings(self) -> Dict[str, Any]:
        """The ``[render]`` settings."""
    @property
    def materials(self) -> List[str]:
        """The names of the scene's materials."""
    @property
    def files(self) -> List[str]:
        """Every file the scene was read from."""

class Render:
    """A path-traced image with its variance, AOVs, samples and provenance."""

    @property
    def mean(self) -> npt.NDArray[np.float32]:
        """The pixel means, (H, W, 3) float32 linear RGB."""
    @property
    def variance(self) -> npt.NDArray[np.float32]:
        """The variance of each pixel's mean, (H, W, 3) float32: from the
        spread of its 4 replicates with the sobol sampler (3 degrees of
        freedom), of its samples with independent (n - 1); NaN while unknown."""
    @property
    def aovs(self) -> Dict[str, npt.NDArray[Any]]:
        """albedo, normal (H, W, 3) float32; samples (H, W) uint32; with
        layers, emitted, direct, indirect and their *_variance."""
    @property
    def samples(self) -> Tuple[int, int]:
        """The sample indices held in every pixel, (start, end)."""
    @property
    def resolution(self) -> Tuple[int, int]:
        """Image width and height in pixels."""
    @property
    def provenance(self) -> Dict[str, str]:
        """What made the image: the EXR header's ``rendeq.*`` entries."""
    @property
    def image_mean(self) -> Tuple[float, float, float]:
        """The mean over the pixels with samples."""
    @property
    def image_mean_standard_error(self) -> Tuple[float, float, float]:
        """The standard error of ``image_mean``."""
    @property
    def stats(self) -> Optional[Dict[str, Any]]:
        """Wall time, samples, rays, truncated and non-finite counts."""
    def save(self, path: PathLike, exposure: float = 0.0) -> None:
        """Writes the ``.exr`` the CLI writes, or a ``.png``."""

def merge(renders: Sequence[Render]) -> Render:
    """Renders of sample ranges of one render, merged exactly."""

def diff(
    image: Image,
    reference: Image,
    *,
    block: int = 16,
    alpha: float = 0.01,
    exposure: float = 0.0,
) -> Dict[str, Any]:
    """``rendeq diff``: the fields of ``--json``; ``agree`` is the verdict."""

def validate(
    *,
    quick: bool = True,
    full: bool = False,
    seed: int = 0,
    threads: Optional[int] = None,
    scenes: Optional[PathLike] = None,
) -> List[Dict[str, Any]]:
    """``rendeq validate``: the rows of ``--json``'s ``checks``."""

def read_exr(path: PathLike) -> Dict[str, npt.NDArray[np.float32]]:
    """Every channel of an EXR, (H, W) float32 by name."""

def info(path: PathLike) -> Dict[str, str]:
    """``rendeq info``: the provenance entries of an EXR's header."""
