"""Runs laid over several host devices give the results of one device."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import jax
import numpy as np

from jaxga.solve import solve

SCRIPT = """
import json, jaxga
r = jaxga.solve("factory20-open", seeds=[5, 6, 7], population=30, generations=8)
print(json.dumps({"devices": __import__("jax").local_device_count(),
                  "tours": r.tours.tolist(), "best": r.best_history.tolist()}))
"""


def test_one_device_equals_several(open20):
    """The same seeds on one host device (a fresh process) and on this process's devices (one
    per core) give bit-identical tours and histories; an odd batch is padded and trimmed."""
    here = solve(open20, seeds=[5, 6, 7], population=30, generations=8)
    env = {**os.environ, "JAXGA_HOST_DEVICES": "1"}
    env.pop("XLA_FLAGS", None)
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                         check=True)
    alone = json.loads(out.stdout.strip().splitlines()[-1])
    assert alone["devices"] == 1
    np.testing.assert_array_equal(here.tours, np.array(alone["tours"]))
    np.testing.assert_array_equal(here.best_history, np.array(alone["best"], dtype=np.float32))
    if (os.cpu_count() or 1) > 1 and "JAXGA_HOST_DEVICES" not in os.environ:
        assert jax.local_device_count() > 1, "this process should run over several devices"
