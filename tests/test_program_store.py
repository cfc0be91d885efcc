"""Programs stored as exports beside the persistent compilation cache: written once, read
back without tracing, replaced when damaged, keyed by the package's source."""

from __future__ import annotations

import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga import program_store
from jaxga.params import variant_ga_params


def _scaled(ga, x, factor):
    return ga.replace(nnc_noise=ga.nnc_noise * factor), x * factor


def _program():
    return jax.jit(_scaled, static_argnames=("factor",))


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setattr(program_store, "folder", lambda: tmp_path)
    return tmp_path


def test_a_stored_program_is_read_back_without_tracing(store, monkeypatch):
    """The first compilation writes one export; a later one (a fresh jit, as in a new
    process) reads it instead of exporting, with the same results, pytrees included."""
    args = (variant_ga_params("memetic"), jnp.arange(4.0))
    first = program_store.compiled(_program(), args, {"factor": 3.0}, "sig")
    assert len(list(store.glob("*" + program_store.SUFFIX))) == 1

    def no_export(*_, **__):
        raise AssertionError("exported again")

    monkeypatch.setattr(jax.export, "export", no_export)
    second = program_store.compiled(_program(), args, {"factor": 3.0}, "sig")
    for a, b in zip(jax.tree.leaves(first(*args)), jax.tree.leaves(second(*args))):
        np.testing.assert_array_equal(a, b)
    ga, x = second(*args)
    assert float(ga.nnc_noise) == pytest.approx(3 * float(args[0].nnc_noise))
    np.testing.assert_array_equal(x, [0.0, 3.0, 6.0, 9.0])


def test_a_damaged_program_is_exported_again(store):
    """A stored file that does not deserialise is replaced by a fresh export."""
    args = (variant_ga_params("memetic"), jnp.arange(2.0))
    program_store.compiled(_program(), args, {"factor": 2.0}, "sig")
    (path,) = store.glob("*" + program_store.SUFFIX)
    path.write_bytes(b"not an export")
    program = program_store.compiled(_program(), args, {"factor": 2.0}, "sig")
    np.testing.assert_array_equal(program(*args)[1], [0.0, 2.0])
    assert path.read_bytes() != b"not an export"


def test_a_stored_program_that_does_not_fit_is_exported_again(store):
    """A stored file of another program under this key (its arguments differ) is replaced by
    this program's export, and the run gets this program."""
    other = (variant_ga_params("memetic"),)
    program_store.compiled(jax.jit(lambda ga: ga), other, {}, "sig")
    (path,) = store.glob("*" + program_store.SUFFIX)
    before = path.read_bytes()
    args = (variant_ga_params("memetic"), jnp.arange(2.0))
    program = program_store.compiled(_program(), args, {"factor": 2.0}, "sig")
    np.testing.assert_array_equal(program(*args)[1], [0.0, 2.0])
    assert path.read_bytes() != before


def test_the_key_follows_the_signature_and_the_source(monkeypatch):
    """Another signature, another version of the package's source or another JAX setting
    that changes a trace is another program."""
    key = program_store._key("sig")
    assert program_store._key("sig") == key and program_store._key("other") != key
    with jax.threefry_partitionable(not jax.config.jax_threefry_partitionable):
        assert program_store._key("sig") != key
    monkeypatch.setattr(program_store, "source_digest", lambda: "changed")
    assert program_store._key("sig") != key


def test_a_store_that_cannot_be_written_only_warns(tmp_path, monkeypatch):
    """Where the folder cannot be written, the program still compiles and runs."""
    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setattr(program_store, "folder", lambda: blocked / "programs")
    args = (variant_ga_params("memetic"), jnp.arange(2.0))
    with pytest.warns(UserWarning, match="could not store"):
        program = program_store.compiled(_program(), args, {"factor": 2.0}, "sig")
    np.testing.assert_array_equal(program(*args)[1], [0.0, 2.0])


def test_the_key_is_the_same_in_another_process():
    """Nothing in the key depends on the process (object addresses, say)."""
    script = "from jaxga import program_store; print(program_store._key('sig'))"
    other = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           check=True).stdout.strip()
    assert other == program_store._key("sig")


@pytest.mark.skipif(sys.platform == "win32", reason="no flock")
def test_a_process_waits_while_another_makes_the_program(store, monkeypatch):
    """While this process makes a program to store, another process asking for the same one
    cannot take its turn (its lock is held); once this one is done, it can."""
    script = ("import fcntl, os, sys\n"
              "handle = os.open(sys.argv[1], os.O_RDONLY)\n"
              "try:\n"
              "    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
              "except BlockingIOError:\n"
              "    print('waits')\n"
              "else:\n"
              "    print('takes its turn')\n")

    def other(path) -> str:
        return subprocess.run([sys.executable, "-c", script, f"{path}.lock"],
                              capture_output=True, text=True, check=True).stdout.strip()

    seen = []
    making = program_store._exported

    def exported(jitted, args, static, path):
        seen.append(other(path))
        return making(jitted, args, static, path)

    monkeypatch.setattr(program_store, "_exported", exported)
    args = (variant_ga_params("memetic"), jnp.arange(2.0))
    program = program_store.compiled(_program(), args, {"factor": 2.0}, "sig")
    np.testing.assert_array_equal(program(*args)[1], [0.0, 2.0])
    (path,) = store.glob("*" + program_store.SUFFIX)
    assert seen == ["waits"] and other(path) == "takes its turn"
