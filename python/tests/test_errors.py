"""Errors are PhotonlabError exceptions with the command line's own messages; a problem in
a file the user wrote is located (file:line:col, also as attributes)."""

import subprocess

import pytest

import photonlab
from conftest import SCENE, TINY

# `resoluton` (sic) on line 3, column 5.
BAD = '(\n    scene: "x.obj",\n    resoluton: (8, 8),\n)\n'


def test_bad_ron_text_raises_with_line_and_column():
    with pytest.raises(photonlab.PhotonlabError) as e:
        photonlab.run(BAD)
    assert str(e.value).startswith("<string>:3:5: "), str(e.value)
    assert "resoluton" in str(e.value) and "`resolution`" in str(e.value), "the message lists the valid fields"
    assert (e.value.file, e.value.line, e.value.column) == ("<string>", 3, 5)


def test_bad_experiment_file_message_is_the_command_lines(tmp_path, cli):
    path = tmp_path / "bad.ron"
    path.write_text(BAD)
    with pytest.raises(photonlab.PhotonlabError) as e:
        photonlab.run(path)
    assert str(e.value).startswith(f"{path}:3:5: ")
    assert (e.value.file, e.value.line, e.value.column) == (str(path), 3, 5)
    o = subprocess.run([str(cli), "run", str(path)], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert o.returncode != 0
    assert o.stderr.strip() == f"error: {e.value}"


def test_unlocated_errors_carry_no_position(tmp_path):
    with pytest.raises(photonlab.PhotonlabError, match="scene file .*missing.obj not found") as e:
        photonlab.render(tmp_path / "missing.obj", size=(8, 8))
    assert (e.value.file, e.value.line, e.value.column) == (None, None, None)
    with pytest.raises(photonlab.PhotonlabError, match="experiment file"):
        photonlab.run(tmp_path / "missing.ron")


def test_bad_set_value_names_the_override():
    with pytest.raises(photonlab.PhotonlabError, match=r"--set photons\.count"):
        photonlab.render(SCENE, size=(8, 8), set={"photons.count": "many"})
    with pytest.raises(photonlab.PhotonlabError, match="unknown --set path `photon.count`"):
        photonlab.render(SCENE, size=(8, 8), set={"photon.count": 10})
    with pytest.raises(photonlab.PhotonlabError, match=r"--size 0 8"):
        photonlab.render(SCENE, size=(0, 8))


def test_a_sweep_file_runs_only_its_base_experiment_on_request(tmp_path):
    path = tmp_path / "sweep.ron"
    path.write_text(
        f'(scene: "{SCENE}", resolution: (8, 8), sweep: (grid: [("photons.count", ["1000", "2000"])]))'
    )
    with pytest.raises(photonlab.PhotonlabError, match="has a `sweep`"):
        photonlab.run(path)
    r = photonlab.run(path, set=TINY, no_sweep=True, threads=1)
    assert r.image.shape == (8, 8, 3)
