"""run() and render(): the image is the run's image.exr to the bit, the report is its
report.json, out=None writes nothing, and set= means --set."""

import json
import os
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

import photonlab
from conftest import REFERENCE, SCENE, TINY


def read_exr_independently(path):
    """image.exr through the OpenEXR project's own reader (not the package's)."""
    with OpenEXR.File(str(path)) as f:
        channels = f.channels()
        rgb = channels["RGB"].pixels if "RGB" in channels else np.stack([channels[c].pixels for c in "RGB"], axis=-1)
    return np.asarray(rgb)


def same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype == np.float32 and np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_render_tiny_scene_image_is_its_exr_bit_for_bit(tmp_path):
    r = photonlab.render(SCENE, size=(16, 16), set=TINY, reference=REFERENCE, threads=2, out=tmp_path)
    assert r.dir is not None and Path(r.dir).parent == tmp_path
    assert r.image.dtype == np.float32 and r.image.shape == (16, 16, 3)
    assert r.image.mean() > 0.05, "the Cornell box is lit"
    exr = read_exr_independently(Path(r.dir) / "image.exr")
    assert same_bits(r.image, exr)
    assert same_bits(photonlab.read_exr(Path(r.dir) / "image.exr"), exr)
    with open(Path(r.dir) / "report.json") as f:
        assert r.report == json.load(f)
    assert r.report["resolution"] == [16, 16] and r.report["threads"] == 2
    # The report's error is the library's comparison of this very image.
    err = photonlab.compare(r.image, REFERENCE)
    assert r.report["error"]["rmse"] == pytest.approx(err["rmse"], rel=1e-12)
    assert {"image.exr", "image.png", "report.json", "experiment.ron"} <= set(os.listdir(r.dir))


def test_out_none_writes_nothing_and_renders_the_same_pixels(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = photonlab.render(SCENE, size=(16, 12), set=TINY, threads=2)
    assert r.dir is None
    assert os.listdir(tmp_path) == [], "a run with out=None wrote files"
    kept = photonlab.render(SCENE, size=(16, 12), set=TINY, threads=2, out=tmp_path / "runs")
    assert r.image.shape == (12, 16, 3)
    assert same_bits(r.image, read_exr_independently(Path(kept.dir) / "image.exr"))


def test_run_takes_an_experiment_file_or_its_text_with_set_overrides(tmp_path):
    text = f"""(
        scene: "{SCENE}",
        resolution: (500, 500),
        stages: (shade: final_gather(spp: 1, gather_rays: 4)),
    )"""
    overrides = {**TINY, "resolution": (10, 6), "shade.spp": 2, "seed": 7}
    from_text = photonlab.run(text, set=overrides, threads=1)
    assert from_text.image.shape == (6, 10, 3)
    assert from_text.report["experiment"] == "experiment" and from_text.report["seed"] == 7
    shade = next(p for p in from_text.report["plan"] if p["slot"] == "shade")
    assert shade["variant"] == "final_gather" and "spp:2" in shade["params"] and "gather_rays:4" in shade["params"]
    path = tmp_path / "tiny.ron"
    path.write_text(text)
    from_file = photonlab.run(path, set=overrides, threads=1)
    assert from_file.report["experiment"] == "tiny"
    assert same_bits(from_file.image, from_text.image), "the same experiment, read from a file or from text"


def test_render_flags_are_the_command_lines(tmp_path):
    r = photonlab.render(SCENE, size=(8, 8), shade="direct", spp=3, threads=1)
    shade = next(p for p in r.report["plan"] if p["slot"] == "shade")
    assert shade["variant"] == "direct" and "spp:3" in shade["params"]
    # --shade is applied before --set and --spp, as on the command line.
    r = photonlab.render(SCENE, size=(8, 8), shade="path", set={"shade.spp": 5}, threads=1)
    assert "spp:5" in next(p for p in r.report["plan"] if p["slot"] == "shade")["params"]


def test_gil_is_released_while_rendering():
    import threading
    import time

    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=tick, daemon=True)
    t.start()
    time.sleep(0.05)
    start = time.perf_counter()
    r = photonlab.render(SCENE, size=(48, 48), shade="path", spp=32, threads=1)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # A thread holding the GIL for the whole render would leave the ticker ~2 ticks
    # (the interpreter's switch interval is 5 ms, but native code never yields it).
    assert end - start > 0.2, f"the render took {end - start:.3f} s: too short to tell"
    assert len(during) >= 0.25 * (end - start) / 0.005, f"{len(during)} ticks in {end - start:.3f} s of rendering"
    assert r.image.shape == (48, 48, 3)
