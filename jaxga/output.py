"""Files written atomically (a temporary file, then a rename), so an interrupted run never
leaves a half-written file behind: JSON and CSV results, ``.npz`` caches and checkpoints."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np


def _write_atomically(path: str | Path, write: Callable[[Any], None], mode: str) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it to ``path``
    (creating its folder); on any failure the temporary file is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({"encoding": "utf-8", "newline": ""} if "b" not in mode else {})) as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (creating its folder)."""
    return _write_atomically(path, lambda f: f.write(text), "w")


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray]) -> Path:
    """Write arrays as an uncompressed ``.npz`` atomically (plain arrays only: it is read back
    with ``allow_pickle=False``)."""
    return _write_atomically(path, lambda f: np.savez(f, **arrays), "wb")


def write_json(path: str | Path, document: Any) -> Path:
    """Write a JSON document atomically."""
    return write_text(path, json.dumps(document, indent=1) + "\n")


def write_csv(path: str | Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write records as CSV atomically; nested ``params`` dicts become ``param.NAME`` columns."""
    flat = [{**{k: v for k, v in r.items() if k != "params"},
             **{f"param.{k}": v for k, v in r.get("params", {}).items()}} for r in rows]
    columns = list(dict.fromkeys(k for r in flat for k in r))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(flat)
    return write_text(path, buffer.getvalue())
