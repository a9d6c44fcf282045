"""photonlab from Python: run photon-mapping experiments, get the image as a numpy array
and the report as a dict.

The renders are the ``photonlab`` command line's own (the same Rust library, built
into this package): ``run`` is ``photonlab run``, ``render`` is ``photonlab render``,
``stages`` is ``photonlab stages`` and ``compare`` gives the metrics of
``photonlab compare``. A render releases the GIL, and Ctrl-C (a notebook's "interrupt
kernel") stops it within a row or a photon batch and raises ``KeyboardInterrupt``.

>>> import photonlab
>>> r = photonlab.run("experiments/cornell_mirror.ron", set={"photons.count": 20000})
>>> r.image.shape, r.report["error"]["rmse"]
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _photonlab
from ._photonlab import PhotonlabError

__all__ = ["Run", "PhotonlabError", "run", "render", "stages", "stages_text", "compare", "read_exr"]

PathLike = Union[str, "os.PathLike[str]"]
"""A file system path: ``str`` or ``pathlib.Path``."""

SetValue = Union[str, int, float, bool, Tuple[Any, ...], List[Any]]
"""A ``set=`` value: written as RON text, as ``--set PATH=VALUE`` takes it."""


@dataclass(frozen=True)
class Run:
    """What a run produced.

    Attributes:
        image: linear RGB radiance, float32, shape (height, width, 3), top row first:
            exactly the pixels the run writes to ``image.exr``.
        report: the run's report as a dict, the content of ``report.json`` (stage
            times, counters, memory, ``error`` against the reference or None, ...).
        dir: the run directory, or None for a run with ``out=None`` (nothing written).
        summary: the stage-time table the command line prints after a run.
    """

    image: np.ndarray
    report: Dict[str, Any]
    dir: Optional[str] = None
    summary: str = field(default="", repr=False)

    def __repr__(self) -> str:
        h, w, _ = self.image.shape
        err = self.report.get("error")
        rmse = f", rmse={err['rmse']:.5g}" if err else ""
        return f"Run({self.report.get('experiment')!r}, {w}x{h}, {self.report.get('total_seconds', 0):.3f} s{rmse}, dir={self.dir!r})"


def _ron(value: SetValue) -> str:
    """A Python value as the RON text ``--set`` parses (a bare string stays as typed, as
    on the command line, so ``"final_gather"`` and ``"scenes/a.obj"`` work unquoted)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_ron(v) for v in value) + ")"
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def _assignments(set: Optional[Mapping[str, SetValue]]) -> List[str]:
    return [f"{path}={_ron(v)}" for path, v in (set or {}).items()]


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _finish(result: Tuple[np.ndarray, str, Optional[str], str]) -> Run:
    image, report, run_dir, summary = result
    return Run(image=image, report=json.loads(report), dir=run_dir, summary=summary)


def _looks_like_ron(text: str) -> bool:
    # An experiment's text opens with `(` (or a comment before it) and a path never does.
    s = text.lstrip()
    return s.startswith(("(", "//", "/*", "#![")) or "\n" in text


def run(
    experiment: PathLike,
    set: Optional[Mapping[str, SetValue]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    *,
    seed: Optional[int] = None,
    name: Optional[str] = None,
    no_sweep: bool = False,
) -> Run:
    """Runs an experiment, as ``photonlab run`` does.

    Args:
        experiment: an experiment file (RON; its relative paths are relative to it) or
            the RON text of one (its relative paths are relative to the working directory;
            errors name it ``<string>``).
        set: overrides, ``{"photons.count": 100000, "shade": "direct"}``: each is
            ``--set PATH=VALUE`` (see ``stages()`` for the paths).
        threads: worker threads (None: the experiment's; 0: every core).
        out: directory to create the run directory in (its files as the command line
            writes them: image.exr, image.png, report.json, trace.json, ...). None
            writes nothing and ``Run.dir`` is None.
        seed: random seed (None: the experiment's).
        name: name of the run directory (refused if it exists); with ``out`` only.
        no_sweep: run a sweep file's base experiment once (``--no-sweep``). A file with
            a ``sweep`` is refused otherwise: loop over ``set=`` in Python instead.

    Raises:
        PhotonlabError: the experiment or its scene cannot be read or run (the message
            starts with file:line:col for a problem in a file).
        KeyboardInterrupt: Ctrl-C stopped the run.
    """
    source = os.fspath(experiment)
    kind = "text" if isinstance(experiment, str) and not os.path.exists(source) and _looks_like_ron(source) else "file"
    return _finish(
        _photonlab.run_experiment(
            kind, source, set=_assignments(set), threads=threads, seed=seed, out=_path(out), name=name, no_sweep=no_sweep
        )
    )


def render(
    scene_path: PathLike,
    size: Optional[Tuple[int, int]] = None,
    shade: Optional[str] = None,
    spp: Optional[int] = None,
    set: Optional[Mapping[str, SetValue]] = None,
    reference: Optional[PathLike] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    *,
    seed: Optional[int] = None,
    name: Optional[str] = None,
) -> Run:
    """Renders a scene file with the default stages, as ``photonlab render`` does.

    The keyword arguments are the command's flags: ``size=(W, H)`` is ``--size W H``
    (default 500x500), ``shade="direct"`` is ``--shade``, ``spp=16`` is ``--spp``,
    ``set`` as in ``run``, ``reference`` an EXR to measure the error against
    (``report["error"]``), ``threads``, ``out``, ``seed`` and ``name`` as in ``run``.
    They are applied in the command line's order: shade, set, spp, then the rest.

    Raises:
        PhotonlabError: the scene cannot be read or a flag's value is wrong.
        KeyboardInterrupt: Ctrl-C stopped the render.
    """
    return _finish(
        _photonlab.run_experiment(
            "scene",
            os.fspath(scene_path),
            set=_assignments(set),
            shade=shade,
            spp=spp,
            size=None if size is None else (int(size[0]), int(size[1])),
            reference=_path(reference),
            threads=threads,
            seed=seed,
            out=_path(out),
            name=name,
        )
    )


def stages() -> Dict[str, List[Dict[str, Any]]]:
    """The stage slots and experiment-wide choices, as ``photonlab stages`` lists them.

    Returns ``{"slots": [...], "choices": [...]}``: each slot is ``{"slot", "stage",
    "variants", "default", "params"}`` (``params``: the default variant's parameters as
    RON text), each choice ``{"name", "variants", "default", "about"}``.
    """
    catalogue: Dict[str, List[Dict[str, Any]]] = json.loads(_photonlab.catalogue())
    return catalogue


def stages_text() -> str:
    """The text ``photonlab stages`` prints."""
    return _photonlab.catalogue_text()


ImageLike = Union[np.ndarray, PathLike, Run]
"""An image: an (H, W, 3) array of linear RGB, a ``Run``, an EXR file or a run directory."""


def _image(x: ImageLike) -> np.ndarray:
    if isinstance(x, Run):
        return x.image
    if isinstance(x, (str, os.PathLike)):
        p = os.fspath(x)
        return read_exr(os.path.join(p, "image.exr") if os.path.isdir(p) else p)
    return np.ascontiguousarray(x, dtype=np.float32)


def compare(image: ImageLike, reference: ImageLike) -> Dict[str, Any]:
    """The library's error metrics of ``image`` against ``reference`` (``photonlab
    compare``'s figures): ``rmse``, ``relmse`` (Rousselle et al. 2011), per-channel
    ``mean_abs_pct`` and ``mean_bias_pct``, and any metric the library adds.

    Each argument is an (H, W, 3) array of linear RGB (converted to float32), a ``Run``,
    an EXR file or a run directory. A larger reference is box-filtered down to the
    image's size, as runs do.

    Raises:
        PhotonlabError: the shapes do not fit (the reference must be at least as large).
    """
    metrics: Dict[str, Any] = json.loads(_photonlab.compare(_image(image), _image(reference)))
    return metrics


def read_exr(path: PathLike) -> np.ndarray:
    """Reads an EXR file (linear RGB) into a float32 (H, W, 3) array, as runs read their
    reference."""
    return _photonlab.read_exr(os.fspath(path))
