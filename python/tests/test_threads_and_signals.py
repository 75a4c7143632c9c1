"""The GIL is released for a render, so Python threads run beside it and two
renders run at once; Ctrl-C stops a render with KeyboardInterrupt and
leaves nothing written."""

import signal
import subprocess
import sys
import textwrap
import threading
import time

import rendeq
from conftest import ROOT, SCENES


def test_python_runs_while_a_render_does():
    scene = rendeq.load(SCENES / "cornell.toml")
    ticks = 0
    rendering = threading.Event()
    finished = threading.Event()

    def count():
        nonlocal ticks
        rendering.wait()
        while not finished.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    rendering.set()
    r = scene.render(spp=64, resolution=(96, 96), threads=1)
    finished.set()
    t.join()
    # a render of this size takes tenths of a second; had it held the GIL,
    # the counter could not have run during it
    assert r.stats["wall_seconds"] > 0.05
    assert ticks > 10, ticks


def test_two_threads_render_at_once_and_get_the_bits_of_one_each():
    scene = rendeq.load(SCENES / "cornell.toml")
    kw = [dict(spp=16, seed=s, resolution=(48, 48), threads=1) for s in (1, 2)]
    alone = [scene.render(**k) for k in kw]
    out = [None, None]
    spans = [None, None]

    def work(i):
        t0 = time.perf_counter()
        out[i] = scene.render(**kw[i])
        spans[i] = (t0, time.perf_counter())

    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(alone, out):
        assert a.mean.tobytes() == b.mean.tobytes()
    # both were inside the render at one moment
    assert max(s[0] for s in spans) < min(s[1] for s in spans)


CHILD = textwrap.dedent("""
    import signal, sys, time
    import rendeq
    # a shell without job control starts background jobs with SIGINT
    # ignored, and Python keeps it so: give this child Python's own handler,
    # as an interactive session has
    signal.signal(signal.SIGINT, signal.default_int_handler)
    scene = rendeq.load(sys.argv[1])
    print("rendering", flush=True)
    try:
        r = scene.render(spp=1_000_000, resolution=(64, 64))
        r.save(sys.argv[2])
    except KeyboardInterrupt:
        print("interrupted after", time.monotonic(), flush=True)
        raise
""")


def test_ctrl_c_raises_keyboard_interrupt_within_a_second(tmp_path):
    out = tmp_path / "never.exr"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(SCENES / "cornell.toml"), str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert child.stdout.readline().strip() == "rendering"
        time.sleep(1.0)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=30)
    finally:
        # a child that ignored the signal must not outlive the test
        child.kill()
    assert "KeyboardInterrupt" in stderr, stderr
    latency = float(stdout.split("interrupted after")[1]) - sent
    print(f"KeyboardInterrupt {latency * 1e3:.0f} ms after SIGINT")
    assert latency < 1.0, latency
    assert child.returncode != 0
    assert not out.exists()
    assert not list(tmp_path.iterdir()), "nothing half-written"
