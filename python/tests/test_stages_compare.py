"""stages() is `photonlab stages` as data; compare() gives the library's metrics."""

import subprocess

import numpy as np
import pytest

import photonlab
from conftest import REFERENCE


def test_stages_lists_every_slot_with_its_variants_and_default():
    s = photonlab.stages()
    slots = {x["slot"]: x for x in s["slots"]}
    # The slots of the registry (systems/registry.rs), in pipeline order.
    assert list(slots) == ["photons", "shadow_photons", "shadow_test", "cache", "photon_tree", "gather", "camera_hits", "shade"]
    assert "sppm" in slots["shade"]["variants"] and "final_gather" in slots["shade"]["variants"]
    for x in s["slots"]:
        assert x["default"] in x["variants"], x
        assert x["params"].startswith("(") and x["params"].endswith(")"), x
    assert slots["photons"]["default"] == "standard" and "count:" in slots["photons"]["params"]
    choices = {c["name"]: c for c in s["choices"]}
    assert choices["direct_light"]["variants"] == ["mis", "ratio"] and choices["direct_light"]["default"] == "mis"
    assert choices["light_sampling"]["variants"] == ["solid_angle", "area"]


def test_stages_text_is_what_the_command_prints(cli):
    o = subprocess.run([str(cli), "stages"], capture_output=True, text=True, timeout=60)
    assert o.returncode == 0
    assert photonlab.stages_text() == o.stdout


def test_each_listed_variant_is_accepted_by_set():
    # Planning only: an 1x1 direct render per variant would cost seconds; instead the
    # default of every slot is set explicitly and the plan must name it.
    s = photonlab.stages()
    overrides = {x["slot"]: x["default"] for x in s["slots"]}
    overrides.update({"photons.count": 500, "photons.caustic_count": 0})
    r = photonlab.render(REFERENCE.parent.parent / "scenes" / "cornell_box.obj", size=(4, 4), set=overrides, threads=1)
    planned = {p["slot"]: p["variant"] for p in r.report["plan"]}
    assert planned == {x["slot"]: x["default"] for x in s["slots"]}


def test_compare_identical_images_is_zero_error():
    ref = photonlab.read_exr(REFERENCE)
    m = photonlab.compare(ref, ref)
    assert m["rmse"] == 0.0 and m["relmse"] == 0.0
    assert m["mean_abs_pct"] == [0.0, 0.0, 0.0] and m["mean_bias_pct"] == [0.0, 0.0, 0.0]


def test_compare_figures_match_numpy():
    rng = np.random.default_rng(3)
    ref = rng.uniform(0.0, 2.0, size=(9, 7, 3)).astype(np.float32)
    img = (ref + rng.normal(0.0, 0.1, size=ref.shape)).astype(np.float32)
    m = photonlab.compare(img, ref)
    d = img.astype(np.float64) - ref.astype(np.float64)
    r = ref.astype(np.float64)
    assert m["rmse"] == pytest.approx(np.sqrt(np.mean(d * d)), rel=1e-12)
    # relMSE of Rousselle et al. 2011 with epsilon 0.01.
    assert m["relmse"] == pytest.approx(np.mean(d * d / (r * r + 0.01)), rel=1e-12)
    # float64 input is converted; a larger reference is box-filtered down (2x2 -> 1).
    big = np.repeat(np.repeat(ref.astype(np.float64), 2, axis=0), 2, axis=1)
    assert photonlab.compare(ref, big)["rmse"] == pytest.approx(0.0, abs=1e-7)


def test_compare_refuses_a_smaller_reference():
    with pytest.raises(photonlab.PhotonlabError, match="at least as large"):
        photonlab.compare(np.zeros((8, 8, 3), np.float32), np.zeros((4, 4, 3), np.float32))
    with pytest.raises(photonlab.PhotonlabError, match=r"\(H, W, 3\)"):
        photonlab.compare(np.zeros((8, 8, 4), np.float32), np.zeros((8, 8, 4), np.float32))
