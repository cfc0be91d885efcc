"""Search options of the memetic variant that add individuals, through solve(): an
infeasible subpopulation and the child by route removal (a file of its own, so that its
programs compile beside tests/test_memetic.py's)."""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxga.solve import solve
from tests.test_memetic import RUN, SETTINGS, SMALL


def test_an_infeasible_subpopulation_and_the_pool_report_feasible_plans_in_any_batch(
        open20):
    """With an infeasible subpopulation, and with it a child by route removal each
    generation (the ejection pool), the runs report feasible plans that the oracle scores as
    their fitness; with both, a run gives exactly its result in another batch of settings
    and seeds, at another place beside other runs, and the population differs from the one
    without the pool. (The other batch has as many runs, so that it runs the same compiled
    program; tests/test_devices.py checks a run alone against its batch, with the default
    search.)"""
    without = dataclasses.replace(SMALL, infeasible=4, pool_steps=0)
    pooled = dataclasses.replace(without, pool_steps=20)
    results = {search: solve(open20, seeds=[5, 2], overrides=SETTINGS, **{**RUN, "search": search})
               for search in (without, pooled)}
    for result in results.values():
        assert result.feasible.all()
        np.testing.assert_allclose(result.fitness, result.cost, rtol=3e-5)
    other = solve(open20, seeds=[2, 9], overrides=SETTINGS[::-1], **{**RUN, "search": pooled})
    for field in ("tours", "best_history", "mean_history"):  # (setting, seed, ...)
        np.testing.assert_array_equal(getattr(other, field)[0, 0],
                                      getattr(results[pooled], field)[1, 1])
    assert not np.array_equal(results[pooled].mean_history, results[without].mean_history)
