"""Batched GA programs kept on disk as exported StableHLO (``jax.export``), so that a later
process with the same configuration and shapes skips tracing as well as compiling
(docs/reliability.md).

XLA's persistent cache (:func:`jaxga.enable_compilation_cache`) keeps compiled executables,
but every process still traces the Python program to find its key: several seconds for the
memetic search. Where that cache is on, a program is exported once, written beside it
(atomically), and later read back and compiled from it, which the persistent cache then
answers. A stored program is keyed by its signature (function, static options, argument
shapes and shardings), the JAX and jaxlib versions, the x64 flag, the devices, and a
digest of the package's own source, so that a changed jaxga never runs an old program (a
module's constants changed at run time, which no source shows, are not seen).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
import warnings
from importlib.metadata import version
from pathlib import Path

import jax

SUFFIX = ".jaxexport"


@functools.cache
def _register_trees() -> None:
    """Let ``jax.export`` serialise the package's pytree nodes (their auxiliary data is the
    dataclass field names)."""
    from .ga.engine import Chunk, GAState
    from .params import GAParams, Params
    from .search.engine import MemeticState

    for cls in (Params, GAParams, GAState, MemeticState):
        jax.export.register_pytree_node_serialization(
            cls, serialized_name=f"jaxga.{cls.__name__}",
            serialize_auxdata=lambda names: json.dumps(list(names)).encode(),
            deserialize_auxdata=lambda data: tuple(json.loads(data)))
    jax.export.register_namedtuple_serialization(Chunk, serialized_name="jaxga.Chunk")


@functools.cache
def source_digest() -> str:
    """SHA-256 of the package's Python source, file by file in name order."""
    root = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def folder() -> Path | None:
    """Where programs are stored: beside XLA's persistent cache, None where it is off."""
    cache = jax.config.jax_compilation_cache_dir
    return Path(cache) / "programs" if cache else None


def _key(signature) -> str:
    devices = jax.devices()
    text = repr((signature, jax.__version__, version("jaxlib"), jax.config.jax_enable_x64,
                 devices[0].platform, len(devices), jax.process_count(), source_digest()))
    return hashlib.sha256(text.encode()).hexdigest()


def compiled(jitted, args, static: dict, signature):
    """``jitted`` compiled for ``args`` and ``static``: from the stored export of
    ``signature`` where there is one, else exported and stored first (where the persistent
    cache is on; else compiled directly). Called with ``args`` alone."""
    where = folder()
    if where is None:
        return jitted.lower(*args, **static).compile()
    _register_trees()
    path = where / (_key(signature) + SUFFIX)
    exported = None
    if path.is_file():
        try:
            exported = jax.export.deserialize(bytearray(path.read_bytes()))
        except Exception:  # a damaged or foreign file: export again and replace it
            exported = None
    if exported is None:
        exported = jax.export.export(jitted)(*args, **static)
        try:
            _write_atomically(path, exported.serialize())
        except OSError as error:  # the store only saves time: the run goes on without it
            warnings.warn(f"could not store the compiled program in {where}: {error}",
                          stacklevel=2)
    return jax.jit(exported.call).lower(*args).compile()


def _write_atomically(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
