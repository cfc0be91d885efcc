"""Batched GA programs kept on disk as exported StableHLO (``jax.export``), so that a later
process with the same configuration and shapes skips tracing as well as compiling
(docs/reliability.md).

XLA's persistent cache (:func:`jaxga.enable_compilation_cache`) keeps compiled executables,
but every process still traces the Python program to find its key: several seconds for the
memetic search. Where that cache is on, a program is exported once, written inside its
folder (atomically), and later read back and compiled from it, which the persistent cache
then answers. Processes that need the same program while none is stored take turns: one
traces and compiles it, the others wait on a lock file beside it and then read it back (an
advisory ``flock``; where there is none, each compiles its own). A stored program is
keyed by its signature (function, static options, argument shapes and shardings), the JAX
and jaxlib versions, JAX's settings that change a trace, the devices, and a digest of the
package's own source, so that a changed jaxga never runs an old program (a module's
constants changed at run time, which no source shows, are not seen).
"""

from __future__ import annotations

import contextlib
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
    from .params import GAParams, Params, Vehicles
    from .search.engine import MemeticState

    for cls in (Params, Vehicles, GAParams, GAState, MemeticState):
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
    """Where programs are stored: ``programs/`` inside XLA's persistent cache folder; None
    where that cache is off or is not a local folder."""
    cache = jax.config.jax_compilation_cache_dir
    return Path(cache) / "programs" if cache and "://" not in str(cache) else None


def _key(signature) -> str:
    from jax._src.config import trace_context  # every setting that changes a trace

    devices = jax.devices()
    # (The context also holds objects that repr by address, which differ in every process.)
    settings = tuple(repr(x) for x in trace_context() if " at 0x" not in repr(x))
    text = repr((signature, jax.__version__, version("jaxlib"), settings,
                 devices[0].platform, len(devices), jax.process_count(), source_digest()))
    return hashlib.sha256(text.encode()).hexdigest()


def compiled(jitted, args, static: dict, signature):
    """``jitted`` compiled for ``args`` and ``static``: from the stored export of
    ``signature`` where there is one that fits, else exported and stored first (where the
    persistent cache is on; else, or where exporting fails, compiled directly). Called with
    ``args`` alone."""
    where = folder()
    if where is None:
        return jitted.lower(*args, **static).compile()
    _register_trees()
    path = where / (_key(signature) + SUFFIX)
    stored = _stored(path, args)
    if stored is not None:
        return stored
    with _turn(path):  # (another process may have stored it in the meantime)
        stored = _stored(path, args)
        return stored if stored is not None else _exported(jitted, args, static, path)


def _stored(path: Path, args):
    """The program stored at ``path`` compiled for ``args``; None where none is stored, or
    the one stored is damaged or does not fit."""
    try:
        return jax.jit(jax.export.deserialize(bytearray(path.read_bytes())).call).lower(
            *args).compile()
    except Exception:
        return None


def _exported(jitted, args, static: dict, path: Path):
    """``jitted`` exported, stored at ``path`` and compiled for ``args``."""
    try:
        exported = jax.export.export(jitted)(*args, **static)
        data = exported.serialize()
    except Exception:  # a program jax.export cannot hold: the store only saves time
        return jitted.lower(*args, **static).compile()
    try:
        _write_atomically(path, data)
    except OSError as error:
        warnings.warn(f"could not store the exported program in {path.parent}: {error}",
                      stacklevel=3)
    return jax.jit(exported.call).lower(*args).compile()


@contextlib.contextmanager
def _turn(path: Path):
    """Held while this process makes the program to be stored at ``path``: an exclusive
    ``flock`` on ``path`` + ``.lock`` (opened read-only, so that the users of a shared cache
    share it too), released by the system should the process die. A no-op in a job of
    several processes (each compiles its own, and JAX writes its cache from the first
    alone), where the platform has no ``fcntl``, and where the lock file cannot be made or
    locked."""
    handle = None
    if jax.process_count() == 1:
        try:
            import fcntl

            path.parent.mkdir(parents=True, exist_ok=True)
            handle = os.open(path.with_name(path.name + ".lock"), os.O_RDONLY | os.O_CREAT,
                             0o666)
            fcntl.flock(handle, fcntl.LOCK_EX)
        except (ImportError, OSError):
            if handle is not None:
                os.close(handle)
            handle = None
    try:
        yield
    finally:
        if handle is not None:
            os.close(handle)  # (which releases the lock)


def _write_atomically(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.chmod(temporary, 0o644)  # readable by others, as XLA's own cache files are
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
