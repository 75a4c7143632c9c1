"""Renders from Python are the CLI's renders: the same EXR bits for the same
scene, seed and spp; exact merges; the arrays and what they mean."""

import subprocess

import numpy as np
import pytest

import rendeq
from conftest import SCENES


def channels_equal(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name


def without_command(p: dict) -> dict:
    """The provenance but the command line and the commit (the CLI on disk
    may be a build of another commit than the package)."""
    return {k: v for k, v in p.items() if k not in ("rendeq.command", "rendeq.commit")}


@pytest.mark.parametrize("layers", [False, True])
def test_the_exr_is_the_clis_bit_for_bit(cli, tmp_path, layers):
    scene = SCENES / "cornell.toml"
    cmd = [str(cli), "render", str(scene), "--spp", "5", "--seed", "3",
           "--resolution", "40x30", "-o", str(tmp_path / "cli.exr")]
    subprocess.run(cmd + (["--layers"] if layers else []), check=True, capture_output=True)
    r = rendeq.load(scene).render(spp=5, seed=3, resolution=(40, 30), layers=layers)
    r.save(tmp_path / "py.exr")
    cli_channels = rendeq.read_exr(tmp_path / "cli.exr")
    channels_equal(rendeq.read_exr(tmp_path / "py.exr"), cli_channels)
    assert without_command(rendeq.info(tmp_path / "py.exr")) == without_command(
        rendeq.info(tmp_path / "cli.exr"))
    assert without_command(r.provenance) == without_command(rendeq.info(tmp_path / "cli.exr"))
    # the arrays are the channels
    for i, c in enumerate("RGB"):
        assert r.mean[..., i].tobytes() == cli_channels[c].tobytes()
        assert r.variance[..., i].tobytes() == cli_channels[f"variance.{c}"].tobytes()
    assert np.array_equal(r.aovs["samples"], cli_channels["samples.Y"].astype(np.uint32))
    if layers:
        assert r.aovs["direct"][..., 0].tobytes() == cli_channels["direct.R"].tobytes()


def test_the_arrays_are_numpys_own(tmp_path):
    r = rendeq.load(SCENES / "cornell.toml").render(spp=2, resolution=(16, 12))
    m = r.mean
    assert m.shape == (12, 16, 3) and m.dtype == np.float32
    assert r.variance.shape == (12, 16, 3)
    assert r.aovs["samples"].dtype == np.uint32 and (r.aovs["samples"] == 2).all()
    assert set(r.aovs) == {"albedo", "normal", "samples"}
    # the buffer was handed over: numpy's array wraps it and is writable
    assert m.flags["C_CONTIGUOUS"] and m.flags["WRITEABLE"]
    m[:] = 0
    assert r.mean.any(), "each access gives a fresh array; the render is not changed"
    assert r.samples == (0, 2)
    assert r.resolution == (16, 12)


def test_sample_ranges_merge_to_the_bits_of_one_render():
    scene = rendeq.load(SCENES / "cornell.toml")
    kw = dict(seed=7, resolution=(24, 20))
    whole = scene.render(samples=(0, 9), **kw)
    parts = [scene.render(samples=r, **kw) for r in [(4, 9), (0, 1), (1, 4)]]
    merged = rendeq.merge(parts)
    assert merged.samples == (0, 9)
    assert merged.mean.tobytes() == whole.mean.tobytes()
    assert merged.variance.tobytes() == whole.variance.tobytes()
    for k in whole.aovs:
        assert merged.aovs[k].tobytes() == whole.aovs[k].tobytes(), k
    assert without_command(merged.provenance) == without_command(whole.provenance)
    # the spp keyword is the range 0..spp
    assert scene.render(spp=9, **kw).mean.tobytes() == whole.mean.tobytes()


def test_merge_refuses_parts_of_other_renders_overlaps_and_gaps():
    scene = rendeq.load(SCENES / "cornell.toml")
    a = scene.render(samples=(0, 2), seed=1, resolution=(8, 8))
    with pytest.raises(rendeq.Error, match=r"renders\[0\] and renders\[1\] are parts of different renders: seed 1 vs 2"):
        rendeq.merge([a, scene.render(samples=(2, 4), seed=2, resolution=(8, 8))])
    with pytest.raises(rendeq.Error, match="overlaps"):
        rendeq.merge([a, scene.render(samples=(1, 3), seed=1, resolution=(8, 8))])
    with pytest.raises(rendeq.Error, match=r"samples 2\.\.3 are in no part"):
        rendeq.merge([a, scene.render(samples=(3, 4), seed=1, resolution=(8, 8))])


def test_every_render_setting_is_a_keyword():
    scene = rendeq.load(SCENES / "cornell.toml")
    r = scene.render(spp=2, seed=5, threads=1, resolution=(10, 10), max_depth=2, rr_depth=4,
                     sampler="sobol", strategy="nee", integrator="simple", layers=True)
    p = r.provenance
    assert (p["rendeq.seed"], p["rendeq.max_depth"], p["rendeq.rr_depth"]) == ("5", "2", "4")
    assert (p["rendeq.sampler"], p["rendeq.strategy"], p["rendeq.integrator"]) == (
        "sobol", "nee", "simple")
    assert p["rendeq.layers"] == "true" and p["rendeq.resolution"] == "10x10"
    assert r.stats["samples"] == 200


def test_diff_takes_renders_paths_and_arrays(tmp_path):
    scene = rendeq.load(SCENES / "cornell.toml")
    a = scene.render(spp=16, seed=1, resolution=(32, 32))
    b = scene.render(spp=16, seed=2, resolution=(32, 32))
    b.save(tmp_path / "b.exr")
    d = rendeq.diff(a, tmp_path / "b.exr")
    assert d["agree"] is True and d["blocks"] == 4 and d["rmse"] > 0
    same = rendeq.diff(a, str(tmp_path / "b.exr"))
    assert same["rmse"] == d["rmse"]
    # an array's noise is unknown; a black image is far from the render
    black = rendeq.diff(a, np.zeros((32, 32, 3)))
    assert black["agree"] is False
    with pytest.raises(rendeq.Error, match=r"\(H, W, 3\)"):
        rendeq.diff(a, np.zeros((32, 32)))


def test_saving_a_png_and_refusing_other_names(tmp_path):
    r = rendeq.load(SCENES / "cornell.toml").render(spp=1, resolution=(8, 8))
    r.save(tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(rendeq.Error, match=r"\.exr or \.png"):
        r.save(tmp_path / "a.tiff")
