"""rendeq from Python: scenes in, numpy images with their variance out.

A thin layer over rendeq's Rust library (the extension ``rendeq._rendeq``);
the guide is docs/guide/python.md in the repository.

>>> import rendeq
>>> scene = rendeq.load("scenes/cornell.toml")
>>> r = scene.render(spp=64, seed=0)
>>> r.mean.shape, r.variance.dtype
((256, 256, 3), dtype('float32'))
"""

from ._rendeq import (
    Error,
    Render,
    Scene,
    __version__,
    diff,
    info,
    load,
    merge,
    read_exr,
    validate,
)

__all__ = [
    "Error",
    "Render",
    "Scene",
    "__version__",
    "diff",
    "info",
    "load",
    "merge",
    "read_exr",
    "validate",
]
