"""Shared fixtures: the repository, its scenes, and the CLI the package is
compared with (``target/release/rendeq``, or ``$RENDEQ_BIN``)."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The rendeq binary, built with ``cargo build --release`` if missing."""
    path = Path(os.environ.get("RENDEQ_BIN", ROOT / "target" / "release" / "rendeq"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "rendeq"], cwd=ROOT, check=True)
    return path


def tiny_scene(albedo=0.5, radius=1.0, resolution=(8, 8)) -> dict:
    """A white-furnace sphere as a dict: albedo a and emission 1 - a inside
    a sphere, so that every pixel's radiance is exactly 1."""
    return {
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, 1], "fov": 90,
                   "resolution": list(resolution)},
        "render": {"spp": 4},
        "material": [{"name": "wall", "type": "lambert", "albedo": [albedo] * 3,
                      "emission": [1 - albedo] * 3, "two_sided": True}],
        "shape": [{"type": "sphere", "center": [0, 0, 0], "radius": radius,
                   "material": "wall"}],
    }
