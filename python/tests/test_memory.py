"""A loop of thousands of renders holds its memory: nothing a render leaves
behind grows with the number of renders."""

import gc

import rendeq
from conftest import tiny_scene


def resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    import os
    return pages * os.sysconf("SC_PAGE_SIZE")


def loop(scene, n):
    for i in range(n):
        r = scene.render(spp=1, seed=i, threads=2)
        r.mean, r.variance, r.aovs, r.provenance
    gc.collect()


def test_thousands_of_renders_hold_their_memory():
    scene = rendeq.Scene.from_dict(tiny_scene(resolution=(16, 16)))
    loop(scene, 300)  # warm-up: the allocator's and numpy's first arenas
    before = resident_bytes()
    loop(scene, 3000)
    grown = resident_bytes() - before
    print(f"resident memory grew by {grown / 1024:.0f} KiB over 3000 renders")
    # one render's film of 16x16 pixels is about 100 KiB: growth per
    # render would show as hundreds of MiB
    assert grown < 8 << 20, grown
