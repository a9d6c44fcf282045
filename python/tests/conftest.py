"""Shared fixtures: the repository's scenes and references, tiny render settings, and
the command-line binary when a build left one (for comparing messages with it)."""

import os
import shutil
from pathlib import Path

import pytest

import photonlab

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenes" / "cornell_box_reflective_sphere.obj"
REFERENCE = REPO / "refs" / "cornell_box_reflective_sphere_ref.exr"
# Few photons and no caustic map: a 16x16 render in a few tens of milliseconds.
TINY = {"photons.count": 3000, "photons.caustic_count": 0}


def pytest_report_header(config):
    return f"photonlab package: {photonlab.__file__}"


@pytest.fixture(autouse=True, scope="session")
def _installed_package():
    # The tests are of the installed package (with its native module), never of the
    # source folder shadowing it.
    assert hasattr(photonlab, "_photonlab"), f"{photonlab.__file__} has no native module: run `pip install ./python`"


@pytest.fixture
def cli():
    """The `photonlab` binary of a `cargo build`/`cargo test` in this checkout, if any."""
    for profile in ("debug", "release"):
        exe = REPO / "target" / profile / "photonlab"
        if exe.is_file() and os.access(exe, os.X_OK):
            return exe
    found = shutil.which("photonlab")
    if found:
        return Path(found)
    pytest.skip("no photonlab binary in target/ (run `cargo build`): the message cannot be compared with the command line's")
