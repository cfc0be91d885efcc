"""The memetic variant through solve() and the CLI: exact reports, chunks, resume, warm start
(a run alone equals the same run in a batch: tests/test_devices.py)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from jaxga.cli import main
from jaxga.errors import JaxgaError
from jaxga.request import MEMETIC_PATIENCE, arguments_of, default_patience
from jaxga.search.config import SearchConfig
from jaxga.solve import solve
from tests.conftest import stop_generation

# restart 2: the runs restart within their 6 generations, so every test below crosses one.
SMALL = SearchConfig(population=6, children=4, neighbours=6, max_moves=30, restart=2)
RUN = dict(variant="memetic", search=SMALL, generations=6, chunk=3)
SETTINGS = [{}, {"speed": 1.5}]


@pytest.fixture(scope="module")
def memetic(open20):
    return solve(open20, seeds=[5, 2], overrides=SETTINGS, **RUN)


def test_memetic_reports_what_the_oracle_scores(memetic):
    """Each run's plan is feasible, its fitness is the oracle's cost (float32 rounding), its
    best history never rises and ends at that fitness; no descent stage runs."""
    assert memetic.stages == 1 and memetic.feasible.all()
    np.testing.assert_allclose(memetic.fitness, memetic.cost, rtol=3e-5)
    assert (np.diff(memetic.best_history, axis=-1) <= 0).all()
    assert not np.array_equal(memetic.best_history[0], memetic.best_history[1])
    np.testing.assert_array_equal(memetic.best_history[..., -1], memetic.fitness)
    # The record holds the options as they ran: the pool's default resolved by the size.
    resolved = dataclasses.replace(SMALL, pool_steps=0)
    assert memetic.request["search"] == {**resolved.__dict__}
    assert SMALL.pool_steps is None and memetic.request["search"]["pool_steps"] == 0
    assert memetic.request["population"] == SMALL.population
    # A record from before a field of the search existed replays the search of its day.
    def replay_without(*names):
        search = {k: v for k, v in memetic.request["search"].items() if k not in names}
        return arguments_of({**memetic.request, "search": search})["search"]

    older = replay_without("eject", "rounds", "eject_moves")
    assert (older.restart, older.eject, older.rounds, older.eject_moves) == (2, False, 2, None)
    oldest = replay_without("restart", "eject", "rounds", "eject_moves", "wide_flexible")
    assert (oldest.restart, oldest.rounds, oldest.wide_flexible) == (None, 1, SMALL.wide)
    assert replay_without("pool_steps").pool_steps == 0  # before the pool: none
    assert arguments_of(memetic.request)["search"] == resolved
    # memetic stops on a stall by default; the paper's variants run all their generations.
    assert memetic.request["patience"] == MEMETIC_PATIENCE
    assert SearchConfig().restart < MEMETIC_PATIENCE  # a stalled run restarts before the stop
    assert default_patience("memetic", 3) == 3 and default_patience("hybrid", None) is None


def test_memetic_resumes_to_the_same_result(memetic, open20, tmp_path):
    """A memetic run interrupted after its first chunk and resumed from the checkpoint ends
    with exactly the uninterrupted run's tours and histories."""
    path = tmp_path / "run.npz"

    def interrupt(update):
        if update.generation == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        solve(open20, seeds=[5, 2], overrides=SETTINGS, checkpoint=path, progress=interrupt,
              **RUN)
    resumed = solve(open20, seeds=[5, 2], overrides=SETTINGS, checkpoint=path, resume=True,
                    **RUN)
    np.testing.assert_array_equal(resumed.tours, memetic.tours)
    np.testing.assert_array_equal(resumed.best_history, memetic.best_history)


def test_one_run_at_a_time_equals_the_whole_batch_at_once(memetic, open20, monkeypatch):
    """On CPU solve() advances each device's memetic runs one at a time (Config.run_tile);
    the whole batch vmapped at once gives bit-identical tours and histories."""
    import sys

    assert sys.modules["jaxga.solve"].RUN_TILE is not None
    monkeypatch.setattr(sys.modules["jaxga.solve"], "RUN_TILE", None)
    together = solve(open20, seeds=[5, 2], overrides=SETTINGS, **RUN)
    np.testing.assert_array_equal(together.tours, memetic.tours)
    np.testing.assert_array_equal(together.best_history, memetic.best_history)
    np.testing.assert_array_equal(together.mean_history, memetic.mean_history)


def test_a_memetic_run_at_its_target_stops_alone(memetic, open20):
    """A memetic run whose target is met after generation 0 runs no generation more (its mean
    history stays flat; without the target it moves), and the batch's other runs, short of
    theirs, end exactly as without a target, every generation run."""
    from jaxga import stop

    targets = [[1e6, 1.0], [1.0, 1.0]]  # (setting, seed): the first run only
    held = solve(open20, seeds=[5, 2], overrides=SETTINGS, stop=stop.TargetCost(targets), **RUN)
    assert held.generations_done == RUN["generations"]
    assert (held.mean_history[0, 0] == held.mean_history[0, 0, 0]).all()
    assert not (memetic.mean_history[0, 0] == memetic.mean_history[0, 0, 0]).all()
    np.testing.assert_array_equal(held.tours[1:], memetic.tours[1:])
    np.testing.assert_array_equal(held.tours[0, 1], memetic.tours[0, 1])
    np.testing.assert_array_equal(held.best_history[0, 1], memetic.best_history[0, 1])


def test_a_stalled_memetic_run_stops_alone(open20):
    """With patience 3 a memetic run stops 3 generations after its best last fell, though its
    restart (after 2) came in between: from there on its population stays as it is, and up
    to there its histories are those it has without the patience, while other runs go on
    improving. Other generations compile nothing new."""
    from jaxga.batch import lowering_count

    longer = {**RUN, "generations": 12}
    free = solve(open20, seeds=[5, 2], overrides=SETTINGS, patience=100, **longer)
    compiled = lowering_count()
    stalled = solve(open20, seeds=[5, 2], overrides=SETTINGS, patience=3, **longer)
    assert lowering_count() == compiled and stalled.request["run_patience"] == 3
    best, held = (r.best_history.reshape(4, -1) for r in (free, stalled))
    mean, held_mean = (r.mean_history.reshape(4, -1) for r in (free, stalled))
    stops = [stop_generation(h, 3) for h in best]
    last = max(g for h in best for g in range(1, h.size) if h[g] < h[g - 1])
    assert any(s is not None and s < last for s in stops)  # one stopped, another went on
    for k, s in enumerate(stops):
        end = held.shape[1] if s is None else s + 1
        np.testing.assert_array_equal(held[k, :end], best[k, :end])
        np.testing.assert_array_equal(held_mean[k, :end], mean[k, :end])
        if s is not None:
            assert (held_mean[k, s:] == held_mean[k, s]).all()
            assert not (mean[k, s:] == mean[k, s]).all()


def test_a_memetic_warm_start_is_kept(memetic, open20):
    """A memetic run warm-started from a run's best plan never ends above it."""
    plan = memetic.plan((0, 0))
    # The base setting twice: the batch of the fixture's shape shares its compiled generations.
    warm = solve(open20, seeds=[5, 2], overrides=[{}, {}], initial=plan, **RUN)
    assert (warm.cost <= plan.cost + 1e-9).all()


def test_search_options_belong_to_memetic(open20):
    """Memetic options given to another variant are refused by name."""
    with pytest.raises(JaxgaError, match="search: options of the memetic variant"):
        solve(open20, variant="hybrid", search=SMALL, generations=1)


def test_cli_memetic(capsys):
    """`jaxga solve --variant memetic --json` runs the memetic engine and reports it."""
    code = main(["solve", "factory20-open", "--variant", "memetic", "--seeds", "2",
                 "--generations", "2", "--population", "6", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == (0 if doc["best"]["feasible"] else 3)
    assert doc["config"]["variant"] == "memetic" and doc["config"]["population"] == 6
    assert doc["config"]["search"]["population"] == 6 and len(doc["runs"]) == 2
