"""Long runs lose nothing: checkpoints after every chunk, and a resumed run (after an
exception, or a process killed outright) ends with the results of an uninterrupted one."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from jaxga.checkpoint import CheckpointError
from jaxga.cli import main
from jaxga.solve import solve
from tests.conftest import devices_env

RUN = dict(seeds=[6, 3, 1], variant="hybrid", population=30, generations=8, chunk=3)


def _same(a, b):
    np.testing.assert_array_equal(a.tours, b.tours)
    np.testing.assert_array_equal(a.best_history, b.best_history)
    np.testing.assert_array_equal(a.mean_history, b.mean_history)
    assert [p.to_dict() for p in a.plans] == [p.to_dict() for p in b.plans]
    assert a.stages == b.stages and a.generations_done == b.generations_done


def test_an_interrupted_solve_resumes_to_the_same_result(open20, tmp_path):
    """Interrupted in its second (descent) stage, the run resumes there: the first stage is not
    run again, and every array and plan equals the uninterrupted run's."""
    full = solve(open20, **RUN)
    assert full.stages >= 2
    path = tmp_path / "run.npz"
    calls = []

    def interrupt(update):
        calls.append(update.generation)
        if len(calls) == 5:  # 3 chunks in stage 1, then the second chunk of stage 2
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        solve(open20, checkpoint=path, progress=interrupt, **RUN)
    assert path.is_file()
    seen = []
    resumed = solve(open20, checkpoint=path, resume=True,
                    progress=lambda u: seen.append(u.generation), **RUN)
    _same(full, resumed)
    assert seen[0] == 8  # the last chunk of stage 2: nothing before it ran again
    again = []
    solve(open20, checkpoint=path, resume=True, progress=lambda u: again.append(u.generation), **RUN)
    assert again == []  # a finished checkpoint computes nothing


def test_a_checkpoint_of_another_run_is_refused(open20, tmp_path):
    """Resuming with other seeds or parameters names the file and refuses."""
    path = tmp_path / "run.npz"
    short = {**RUN, "generations": 3, "descent_attempts": 1}
    solve(open20, checkpoint=path, **short)
    with pytest.raises(CheckpointError, match="belongs to another run"):
        solve(open20, checkpoint=path, resume=True, **{**short, "seeds": [7]})
    with pytest.raises(CheckpointError, match="belongs to another run"):
        solve(open20, checkpoint=path, resume=True, **{**short, "descent_attempts": 2})
    with pytest.raises(CheckpointError, match=str(path)):
        solve(open20, checkpoint=path, resume=True, overrides={"speed": 1.0}, **short)


def _outputs(folder):
    doc = json.loads((folder / "solve.json").read_text())
    doc.pop("timing")
    return doc


@pytest.mark.slow
def test_a_killed_cli_run_resumes_to_the_same_outputs(tmp_path, capsys):
    """`jaxga solve --out DIR` killed with SIGKILL mid-run (a process of two host devices)
    leaves a checkpoint; the same command with --resume (in this process, of one device)
    finishes it, and its outputs equal those of a run never interrupted."""
    args = ["solve", "factory20-open", "--seeds", "2", "--variant", "hybrid", "--population", "30",
            "--generations",
            "20", "--policy", "flexible", "--descent-attempts", "1", "--quiet"]
    killed = tmp_path / "killed"
    env = devices_env(2)  # its checkpoint resumes here, on one device
    process = subprocess.Popen([sys.executable, "-m", "jaxga.cli", *args, "--out", str(killed)],
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    checkpoint = killed / "checkpoint.npz"
    deadline = time.monotonic() + 300
    while not checkpoint.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert process.returncode == -signal.SIGKILL, process.stderr.read().decode()
    assert checkpoint.exists() and not (killed / "solve.json").exists()

    assert main(args + ["--out", str(killed)]) == 2  # no silent restart over the checkpoint
    assert "add --resume" in capsys.readouterr().err
    assert main(args + ["--out", str(killed), "--resume"]) == 0
    assert not checkpoint.exists()
    straight = tmp_path / "straight"
    assert main(args + ["--out", str(straight)]) == 0
    assert _outputs(killed) == _outputs(straight)


def test_a_checkpoint_fingerprint_ignores_only_what_cannot_change_results():
    """Two memetic requests that differ in the search's lanes or the time limit have one
    fingerprint (a checkpoint resumes across them); any other search option tells them
    apart."""
    from jaxga.request import identity

    search = {"population": 16, "children": 16, "lanes": 2}
    request = {"variant": "memetic", "search": search, "time_limit": None}
    same = identity(request, 1)
    assert identity({**request, "search": {**search, "lanes": None}, "time_limit": 5.0}, 1) == same
    assert identity({**request, "search": {**search, "children": 8}}, 1) != same
