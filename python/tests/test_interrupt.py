"""Ctrl-C stops a render: SIGINT during a long render raises KeyboardInterrupt within a
fraction of a second (the run is cancelled between rows or photon batches), and the next
render runs normally."""

import os
import signal
import threading
import time

import pytest

import photonlab
from conftest import SCENE, TINY

# Renders that take tens of seconds uninterrupted (about a minute of CPU on this
# machine kind) and poll often: 256 rows of path tracing at ~0.1-0.2 s a row, or ten
# million photons cast in batches of a few thousand.
LONG = {
    "rows": dict(size=(256, 256), shade="path", spp=64),
    "photons": dict(size=(8, 8), set={"photons.count": 10_000_000, "photons.caustic_count": 0}),
}
SIGNAL_AFTER = 0.5


@pytest.mark.parametrize("what", sorted(LONG))
def test_sigint_stops_a_long_render(what):
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a notebook
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(SIGNAL_AFTER, interrupt)
    start = time.perf_counter()
    try:
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            photonlab.render(SCENE, threads=2, **LONG[what])
        stopped = time.perf_counter()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert sent, f"the render ended after {time.perf_counter() - start:.2f} s, before the signal"
    assert stopped - sent[0] < 1.5, f"KeyboardInterrupt came {stopped - sent[0]:.2f} s after SIGINT"
    # The package is usable afterwards (no cancelled state left behind).
    r = photonlab.render(SCENE, size=(8, 8), set=TINY, threads=2)
    assert r.image.shape == (8, 8, 3) and r.image.mean() > 0.0
