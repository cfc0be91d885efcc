"""A batch over two JAX processes (jax.distributed on localhost) gives one process's results."""

from __future__ import annotations

import json
import socket
import subprocess
import sys

import numpy as np

from jaxga.solve import solve
from tests.conftest import devices_env

OPTIONS = dict(seeds=[5, 6, 7], variant="hybrid", population=20, generations=4, descend=False)

SCRIPT = f"""
import json, sys, jaxga, jax
jax.distributed.initialize(coordinator_address=sys.argv[1], num_processes=2,
                           process_id=int(sys.argv[2]))
r = jaxga.solve("factory20-open", **{OPTIONS!r})
print(json.dumps({{"processes": jax.process_count(), "devices": jax.device_count(),
                  "tours": r.tours.tolist(), "best": r.best_history.tolist()}}))
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def test_two_processes_equal_one(open20):
    """Two processes, one host device each, share a batch of three runs (padded to the two
    devices); each gets every run's tour and history, bit-identical to this process's."""
    here = solve(open20, **OPTIONS)
    env = devices_env(1)
    address = f"localhost:{_free_port()}"
    workers = [subprocess.Popen([sys.executable, "-c", SCRIPT, address, str(i)], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for i in range(2)]
    try:
        outputs = [w.communicate(timeout=240) for w in workers]
    finally:
        for w in workers:
            w.kill()
    for w, (out, err) in zip(workers, outputs):
        assert w.returncode == 0, err
        got = json.loads(out.strip().splitlines()[-1])
        assert (got["processes"], got["devices"]) == (2, 2)
        np.testing.assert_array_equal(here.tours, np.array(got["tours"]))
        np.testing.assert_array_equal(here.best_history, np.array(got["best"], dtype=np.float32))
