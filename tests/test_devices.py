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
from tests.conftest import one_device_env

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
# Runs the one-device process makes alone, as (setting, seed) of the batch, and their options
# there; None: the whole batch. A memetic program costs half a minute to compile, so one
# process checks both that a run alone equals the same run in a batch and that one device
# equals several (the hybrid case checks the second on the same batch).
ALONE = {"hybrid": None, "memetic": ((1, 1), {"seeds": [2], "overrides": {"speed": 1.5}})}


def _solve(options: dict):
    options = dict(options)
    if "search" in options:
        options["search"] = SearchConfig(**options["search"])
    return solve("factory20-open", **options)


@pytest.mark.parametrize("variant", RUNS)
def test_one_device_equals_several(variant):
    """The same runs on one host device (a fresh process) and on this process's devices (one
    per core) give bit-identical tours and histories, an odd batch padded and trimmed; for
    memetic the fresh process runs one of the batch's runs alone."""
    here = _solve(RUNS[variant])
    there = RUNS[variant]
    tours, best = here.tours, here.best_history
    if ALONE[variant] is not None:
        index, options = ALONE[variant]
        there = {**there, **options}
        tours, best = tours[index][None], best[index][None]
    out = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(there)], env=one_device_env(),
                         capture_output=True, text=True, check=True)
    alone = json.loads(out.stdout.strip().splitlines()[-1])
    assert alone["devices"] == 1
    np.testing.assert_array_equal(tours, np.array(alone["tours"]))
    np.testing.assert_array_equal(best, np.array(alone["best"], dtype=np.float32))
    if (os.cpu_count() or 1) > 1 and "JAXGA_HOST_DEVICES" not in os.environ:
        assert jax.local_device_count() > 1, "this process should run over several devices"


def test_runs_are_dealt_over_the_devices():
    """Run r sits on device r mod D, so that the seeds of one setting share every device;
    the places are a permutation of the padded runs."""
    from jaxga.batch import interleaved

    order = interleaved(6, 2)
    np.testing.assert_array_equal(order, [0, 2, 4, 1, 3, 5])
    np.testing.assert_array_equal(np.sort(interleaved(12, 4)), np.arange(12))
    assert (interleaved(12, 4).reshape(4, 3) % 4 == np.arange(4)[:, None]).all()  # a row a device
    np.testing.assert_array_equal(interleaved(5, 1), np.arange(5))
