"""Runs laid over several host devices give the results of one device."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import jax
import numpy as np
import pytest

from jaxga.search.config import SearchConfig

from jaxga.solve import solve

SCRIPT = """
import json, sys, jaxga
options = json.loads(sys.argv[1])
if "search" in options:
    options["search"] = jaxga.SearchConfig(**options["search"])
r = jaxga.solve("factory20-open", **options)
print(json.dumps({"devices": __import__("jax").local_device_count(),
                  "tours": r.tours.tolist(), "best": r.best_history.tolist()}))
"""
RUNS = {
    "hybrid": {"variant": "hybrid", "seeds": [5, 6, 7], "population": 30, "generations": 8},
    # the batch shape and options of tests/test_memetic.py's runs: one compilation for both
    "memetic": {"variant": "memetic", "seeds": [5, 2], "generations": 6, "chunk": 3,
                "overrides": [{}, {"speed": 1.5}],
                "search": {"population": 6, "children": 4, "neighbours": 6, "max_moves": 30,
                           "restart": 2}},
}


@pytest.mark.parametrize("variant", RUNS)
def test_one_device_equals_several(open20, variant):
    """The same seeds on one host device (a fresh process) and on this process's devices (one
    per core) give bit-identical tours and histories; an odd batch is padded and trimmed."""
    options = dict(RUNS[variant])
    if "search" in options:
        options["search"] = SearchConfig(**options["search"])
    here = solve(open20, **options)
    env = {**os.environ, "JAXGA_HOST_DEVICES": "1"}
    env.pop("XLA_FLAGS", None)
    out = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(RUNS[variant])], env=env,
                         capture_output=True, text=True, check=True)
    alone = json.loads(out.stdout.strip().splitlines()[-1])
    assert alone["devices"] == 1
    np.testing.assert_array_equal(here.tours, np.array(alone["tours"]))
    np.testing.assert_array_equal(here.best_history, np.array(alone["best"], dtype=np.float32))
    if (os.cpu_count() or 1) > 1 and "JAXGA_HOST_DEVICES" not in os.environ:
        assert jax.local_device_count() > 1, "this process should run over several devices"
