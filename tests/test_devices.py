"""Runs laid over several host devices give the results of one device."""

from __future__ import annotations

import json
import subprocess
import sys

import jax
import numpy as np
import pytest

from jaxga.search.config import SearchConfig

from jaxga.solve import solve
from tests.conftest import devices_env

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
# The tests run on one host device (tests/conftest.py); the fresh process runs on SEVERAL.
SEVERAL = 2
# Runs the fresh process makes alone, as (setting, seed) of the batch, and their options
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
    """The same runs on this process's one host device and on several (a fresh process)
    give bit-identical tours and histories, an odd batch padded and trimmed; for memetic the
    fresh process runs one of the batch's runs alone."""
    assert jax.local_device_count() == 1, "the tests run on one host device (tests/conftest.py)"
    here = _solve(RUNS[variant])
    there = RUNS[variant]
    tours, best = here.tours, here.best_history
    if ALONE[variant] is not None:
        index, options = ALONE[variant]
        there = {**there, **options}
        tours, best = tours[index][None], best[index][None]
    out = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(there)],
                         env=devices_env(SEVERAL), capture_output=True, text=True, check=True)
    spread = json.loads(out.stdout.strip().splitlines()[-1])
    assert spread["devices"] == SEVERAL
    np.testing.assert_array_equal(tours, np.array(spread["tours"]))
    np.testing.assert_array_equal(best, np.array(spread["best"], dtype=np.float32))


def test_runs_are_dealt_over_the_devices():
    """Run r sits on device r mod D, so that the seeds of one setting share every device;
    the places are a permutation of the padded runs."""
    from jaxga.batch import interleaved

    order = interleaved(6, 2)
    np.testing.assert_array_equal(order, [0, 2, 4, 1, 3, 5])
    np.testing.assert_array_equal(np.sort(interleaved(12, 4)), np.arange(12))
    assert (interleaved(12, 4).reshape(4, 3) % 4 == np.arange(4)[:, None]).all()  # a row a device
    np.testing.assert_array_equal(interleaved(5, 1), np.arange(5))
