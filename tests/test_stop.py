"""Stopping criteria (jaxga.stop) on their own and inside solve()."""

from __future__ import annotations

import numpy as np
import pytest

from jaxga import stop
from jaxga.batch import run_thresholds
from jaxga.errors import JaxgaError
from jaxga.solve import repeat, solve
from tests.conftest import stop_generation

SMALL = dict(variant="hybrid", population=30, generations=40, chunk=4, descend=False)
OPTIMUM = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13]]


def _status(best, run_s=1.0, weight=1000.0):
    best = np.asarray(best, float)
    return stop.Status(run_s, best.shape[1] - 1, best, np.full(best.shape[0], weight))


def test_criteria_fire_only_when_every_run_meets_them():
    """Each criterion holds for a batch only when it holds for every run, and `|` holds when
    any of its parts does; a stage criterion ends the stage, not the call."""
    target = stop.TargetCost(300.0)
    assert target.ends_call(_status([[310, 300.001], [305, 299]]))
    assert not target.ends_call(_status([[310, 300.01], [305, 299]]))
    feasible = stop.FirstFeasible()
    assert feasible.ends_call(_status([[2000, 999]], weight=1000))
    assert not feasible.ends_call(_status([[999, 999], [2000, 1500]], weight=1000))
    stalled = stop.NoImprovement(2)
    assert stalled.ends_stage(_status([[5, 4, 4, 4]])) and not stalled.ends_call(_status([[5, 4, 4, 4]]))
    assert not stalled.ends_stage(_status([[5, 4, 4, 4], [5, 5, 4, 3]]))
    # It also stops each run on its own; of several patiences, the shortest is the first met.
    assert stalled.run_patience() == 2 and stop.MaxRuntime(1).run_patience() is None
    assert (stop.NoImprovement(5) | stalled | stop.MaxRuntime(1)).run_patience() == 2
    # A stage ends once every run has stopped, each by its target or its patience.
    either = stop.TargetCost(3.0, rtol=0.0) | stalled
    assert either.ends_stage(_status([[5, 3, 3, 3], [5, 4, 4, 4]]))
    assert not either.ends_call(_status([[5, 3, 3, 3], [5, 4, 4, 4]]))
    assert not either.ends_stage(_status([[5, 4, 4, 4], [5, 5, 4, 4]]))
    # The patience counts from the least cost so far (a GA without elites may lose it).
    assert stalled.ends_stage(_status([[5, 4, 6, 5]])) and not stalled.ends_stage(_status([[5, 6, 4, 5]]))
    clock = stop.MaxRuntime(2.0)
    assert clock.ends_call(_status([[1]], run_s=2.0)) and not clock.ends_call(_status([[1]], run_s=1.9))
    per_setting = stop.TargetCost([[300.0], [200.0]])
    shaped = _status([[301, 300], [300, 299], [250, 200], [205, 199]])._replace(batch_shape=(2, 2))
    assert per_setting.ends_call(shaped)
    assert not per_setting.ends_call(shaped._replace(best=shaped.best[[0, 1, 0, 1]]))
    with pytest.raises(JaxgaError, match="broadcast"):
        stop.TargetCost([1.0, 2.0, 3.0]).ends_call(shaped)
    either = clock | target
    assert either.ends_call(_status([[299]], run_s=0.1)) and repr(either) == "MaxRuntime(2.0) | TargetCost(300.0)"


def test_run_targets_are_each_runs_own_and_agree_with_the_engines_float32():
    """TargetCost gives each run its threshold (an AnyOf the least demanding of its targets,
    other criteria none); the engine's float32 threshold is the largest float32 at most the
    host's, so that a float32 best meets one exactly when it meets the other."""
    shape = (2, 3)
    per_setting = stop.TargetCost([[300.0], [200.0]], rtol=0.0)
    np.testing.assert_array_equal(per_setting.run_targets(shape), [300.0] * 3 + [200.0] * 3)
    either = per_setting | stop.TargetCost(250.0, rtol=0.0) | stop.MaxRuntime(5)
    np.testing.assert_array_equal(either.run_targets(shape), [300.0] * 3 + [250.0] * 3)
    assert (stop.MaxRuntime(5) | stop.NoImprovement(3)).run_targets(shape) is None
    # Each run at the target of another criterion: no one criterion holds, the batch stops.
    crossed = stop.TargetCost([[100.0], [200.0]], rtol=0.0) | stop.TargetCost([[200.0], [100.0]],
                                                                            rtol=0.0)
    at = _status([[300, 150], [300, 150]])._replace(batch_shape=(2, 1))
    assert crossed.ends_call(at) and crossed.ends_stage(at)
    assert not crossed.ends_call(at._replace(best=np.array([[300.0, 150], [300, 250]])))
    assert (run_thresholds(None, 2) == -np.inf).all()
    rng = np.random.default_rng(0)
    wide = rng.uniform(100, 5000, 1000) * (1 + 1e-5)
    narrow = run_thresholds(wide, wide.size)
    assert narrow.dtype == np.float32 and (narrow.astype(np.float64) <= wide).all()
    assert (np.nextafter(narrow, np.float32(np.inf)).astype(np.float64) > wide).all()


def test_a_run_at_its_target_stops_and_the_others_go_on(open20):
    """A run whose target is met at once leaves its population as it is (its best and mean
    histories stay flat), while the batch's other run, short of its own, runs every
    generation exactly as it would without a target; the call ends at its generations."""
    free = solve(open20, seeds=[0, 1], **SMALL)
    held = solve(open20, seeds=[0, 1], stop=stop.TargetCost([1e6, 1.0]), **SMALL)
    assert held.generations_done == free.generations_done == 40
    for history in (held.best_history[0], held.mean_history[0]):
        assert (history == history[0]).all()
    assert not (free.mean_history[0] == free.mean_history[0, 0]).all()
    np.testing.assert_array_equal(held.tours[1], free.tours[1])
    np.testing.assert_array_equal(held.mean_history[1], free.mean_history[1])
    # The targets are part of the request: repeat() stops each run where this call did.
    assert held.request["targets"] == [1e6 + 1e-5 * 1e6, 1.0 + 1e-5]
    assert "targets" not in free.request
    again = repeat(held.request)
    np.testing.assert_array_equal(again.mean_history, held.mean_history)


def test_a_stalled_run_stops_as_it_would_alone(open20):
    """With a patience, each run stops once its own best has not improved for that long: its
    population stays as it is from that generation on, and its tour and histories are the
    ones it gives alone, whatever else its batch holds; the call ends once every run has
    stopped. The patience is part of the request."""
    patience = 6
    batch = solve(open20, seeds=[0, 1], patience=patience, **SMALL)
    stops = [stop_generation(h, patience) for h in batch.best_history]
    assert None not in stops and stops[0] != stops[1]
    assert batch.generations_done == -(-max(stops) // SMALL["chunk"]) * SMALL["chunk"] < 40
    for k, seed in enumerate((0, 1)):
        alone = solve(open20, seeds=[seed], patience=patience, **SMALL)
        g = alone.generations_done + 1
        np.testing.assert_array_equal(alone.tours[0], batch.tours[k])
        np.testing.assert_array_equal(alone.best_history[0], batch.best_history[k, :g])
        np.testing.assert_array_equal(alone.mean_history[0], batch.mean_history[k, :g])
        for history in (batch.best_history[k], batch.mean_history[k]):
            assert (history[stops[k]:] == history[stops[k]]).all()
    assert batch.request["run_patience"] == patience
    np.testing.assert_array_equal(repeat(batch.request).mean_history, batch.mean_history)


def test_runs_of_other_lengths_share_one_program(open20):
    """The generations are a traced number: a call of other generations compiles nothing
    new, and its runs are the first generations of the longer ones."""
    from jaxga.batch import lowering_count

    short = solve(open20, seeds=[0, 1], **{**SMALL, "generations": 5})
    compiled = lowering_count()
    long = solve(open20, seeds=[0, 1], **{**SMALL, "generations": 9})
    assert lowering_count() == compiled
    assert (short.generations_done, long.generations_done) == (5, 9)
    np.testing.assert_array_equal(long.mean_history[:, :6], short.mean_history)


@pytest.mark.parametrize("make, words", [
    (lambda: stop.MaxRuntime(0), "MaxRuntime.seconds"),
    (lambda: stop.NoImprovement(2.5), "NoImprovement.generations"),
    (lambda: stop.TargetCost(float("nan")), "TargetCost.cost"),
    (lambda: stop.MaxRuntime(1) | 5, "criterion"),
])
def test_bad_criteria_are_named(make, words):
    """A criterion built from a bad value raises the library's error naming it."""
    with pytest.raises(JaxgaError, match=words):
        make()


def test_solve_stops_at_the_target_cost(open20):
    """With a target every run can meet at once, solve stops after the first chunk that meets
    it; `stop` must be a criterion."""
    loose = solve(open20, seeds=[0, 1], stop=stop.TargetCost(1e6), **SMALL)
    assert loose.generations_done == 4
    first = solve(open20, seeds=[0, 1], stop=stop.FirstFeasible(), **SMALL)
    assert first.generations_done == 4 and first.feasible.all()
    with pytest.raises(JaxgaError, match="stop"):
        solve(open20, stop=60, **SMALL)


def test_a_warm_start_enters_the_population(open20):
    """A warm-start plan is in every run's initial population: generation 0's best is at most
    its cost, the record holds it and repeat() reproduces the call."""
    plan = solve(open20, seeds=[3], initial=OPTIMUM, variant="hybrid", population=30,
                 generations=0, descend=False)
    assert plan.best_history[0, 0] == pytest.approx(302.2325, rel=1e-5)
    assert plan.cost[0] == pytest.approx(302.2325, abs=1e-3)
    assert plan.request["initial"] == [OPTIMUM]
    again = repeat(plan.request)
    np.testing.assert_array_equal(again.tours, plan.tours)
    cold = solve(open20, seeds=[3], variant="hybrid", population=30, generations=0,
                 descend=False)
    assert cold.best_history[0, 0] > plan.best_history[0, 0]
    assert repr(plan) == ("Result('factory20-open', variant='hybrid', batch_shape=(1,), "
                          "best=302.2325 yuan with 3 UAVs (feasible), 1/1 runs feasible)")


@pytest.mark.parametrize("initial, words", [
    ([[2, 16], [14, 5]], "every point"),
    ([[99] + list(range(1, 21))], "point 99"),
])
def test_a_bad_warm_start_is_named(open20, initial, words):
    """A warm start that misses a point or names an unknown one is refused by name."""
    with pytest.raises(JaxgaError, match=f"initial: plan 1.*{words}"):
        solve(open20, initial=initial, **SMALL)
