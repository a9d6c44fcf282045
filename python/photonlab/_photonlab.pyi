"""Type stubs of the native module (Rust, PyO3). Use the functions of ``photonlab``:
these take the arguments in the shape the Rust side wants."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

class PhotonlabError(Exception):
    """An experiment or scene that cannot be read or run. The message is the command
    line's; for a problem in a file it starts with file:line:col."""

    file: Optional[str]
    """The file a located error points into, else None."""
    line: Optional[int]
    """1-based line of a located error, else None."""
    column: Optional[int]
    """1-based column of a located error, else None."""

def run_experiment(
    kind: str,
    source: str,
    *,
    set: List[str],
    shade: Optional[str] = None,
    spp: Optional[int] = None,
    size: Optional[Tuple[int, int]] = None,
    reference: Optional[str] = None,
    threads: Optional[int] = None,
    seed: Optional[int] = None,
    out: Optional[str] = None,
    name: Optional[str] = None,
    no_sweep: bool = False,
) -> Tuple[npt.NDArray[np.float32], str, Optional[str], str]:
    """Runs an experiment; ``kind`` is ``"file"``, ``"text"`` (RON) or ``"scene"``
    (``photonlab render``). Returns (image, report JSON, run directory, summary)."""

def read_exr(path: str) -> npt.NDArray[np.float32]: ...
def compare(image: npt.NDArray[np.float32], reference: npt.NDArray[np.float32]) -> str:
    """The error metrics as JSON text."""

def catalogue() -> str:
    """The stage catalogue as JSON text."""

def catalogue_text() -> str: ...
