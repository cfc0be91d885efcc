"""Checkpoints of a :func:`jaxga.solve` call: all it needs to resume after an interruption and
end with exactly the results of an uninterrupted run.

A checkpoint is one ``.npz`` file (plain arrays plus a JSON header, read back with
``allow_pickle=False``), rewritten atomically after every chunk of generations. It holds the
GA stages already finished (their best tours and histories), the descent attempts each run
has left, and
the stage in progress: its populations, their costs and PRNG keys, and its histories so far.
A resumed run continues from that state with the same compiled program; since the key
travels in the state, the generations it runs are the ones the interrupted run would have.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .errors import JaxgaError
from .output import write_npz

FORMAT = 5
STAGE_ARRAYS = ("tour", "starts", "cost", "best_history", "mean_history")
STATE_ARRAYS = ("best", "mean", "tour", "starts", "cost")
ENGINE_PREFIX = "state."  # the engine state's fields (the PRNG key as its key data)


class CheckpointError(JaxgaError):
    """A checkpoint that cannot be used: unreadable, or written by another request."""


def fingerprint(request: dict[str, Any]) -> str:
    """A short hash of everything that decides a run's results (a JSON-able mapping)."""
    text = json.dumps(request, sort_keys=True, default=_plain)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON-able: {value!r}")


@dataclasses.dataclass
class Checkpoint:
    """The progress of one solve() call.

    Attributes:
        fingerprint: of the request it belongs to (see :func:`fingerprint`).
        stages: the finished GA stages, each a mapping of :data:`STAGE_ARRAYS` (leading axis:
            runs) plus ``generations_done`` and ``run_s``.
        attempts_left: (R,) int, the descent stages each run may still try at its current
            fleet cap after the last finished stage (0: it descends no more).
        current: the stage in progress (None between stages): :data:`STATE_ARRAYS`, the
            engine state's arrays (names starting :data:`ENGINE_PREFIX`), plus
            ``done`` (generations), ``run_s`` and ``stopped`` (a stopping rule ended it).
    """

    fingerprint: str
    stages: list[dict[str, Any]]
    attempts_left: np.ndarray
    current: dict[str, Any] | None


def save(path: str | Path, checkpoint: Checkpoint) -> Path:
    """Write ``checkpoint`` to ``path`` atomically."""
    arrays: dict[str, np.ndarray] = {"attempts_left": np.asarray(checkpoint.attempts_left, np.int64)}
    header: dict[str, Any] = {"format": FORMAT, "fingerprint": checkpoint.fingerprint,
                              "stages": [], "current": None}
    for k, stage in enumerate(checkpoint.stages):
        arrays.update({f"stage{k}.{name}": np.asarray(stage[name]) for name in STAGE_ARRAYS})
        header["stages"].append({"generations_done": int(stage["generations_done"]),
                                 "run_s": float(stage["run_s"])})
    if checkpoint.current is not None:
        current = checkpoint.current
        arrays.update({f"current.{name}": np.asarray(value) for name, value in current.items()
                       if name in STATE_ARRAYS or name.startswith(ENGINE_PREFIX)})
        header["current"] = {"done": int(current["done"]), "run_s": float(current["run_s"]),
                             "stopped": bool(current["stopped"])}
    arrays["header"] = np.asarray(json.dumps(header))
    return write_npz(path, arrays)


def load(path: str | Path, expected: str) -> Checkpoint | None:
    """The checkpoint at ``path`` (None when there is none).

    Raises:
        CheckpointError: the file is unreadable, or belongs to another request than the one
            whose fingerprint is ``expected``.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        header = json.loads(str(arrays.pop("header")))
        if header.get("format") != FORMAT:
            raise ValueError(f"format {header.get('format')!r}, expected {FORMAT}")
        stages = [{**{name: arrays[f"stage{k}.{name}"] for name in STAGE_ARRAYS}, **info}
                  for k, info in enumerate(header["stages"])]
        current = None
        if header["current"] is not None:
            saved = {name.removeprefix("current."): value for name, value in arrays.items()
                     if name.startswith("current.")}
            current = {**{name: saved[name] for name in STATE_ARRAYS},
                       **{name: value for name, value in saved.items()
                          if name.startswith(ENGINE_PREFIX)}, **header["current"]}
        checkpoint = Checkpoint(header["fingerprint"], stages, arrays["attempts_left"], current)
    except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint ({exc}); delete it to start "
                              "afresh") from None
    if checkpoint.fingerprint != expected:
        raise CheckpointError(
            f"{path}: the checkpoint belongs to another run (scenario, parameters, seeds, GA "
            "options or target costs differ); delete it or choose another folder")
    return checkpoint
