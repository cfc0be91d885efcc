"""solve(): batching, determinism, elitism, no recompilation, and results scored by the oracle."""

from __future__ import annotations

import numpy as np
import pytest

import jaxga
from jaxga.errors import JaxgaError, ParameterError
from jaxga.evaluate import penalised_cost
from jaxga.batch import lowering_count
from jaxga.solve import solve

SMALL = dict(variant="hybrid", population=30, generations=8, descend=False)  # one GA stage


@pytest.fixture(scope="module")
def alone(open20):
    return solve(open20, seeds=[5], **SMALL)


@pytest.fixture(scope="module")
def batch(open20):
    return solve(open20, seeds=[9, 5, 2], **SMALL)


def test_same_seed_alone_or_in_a_batch(alone, batch, open20):
    """A run's result does not depend on the batch around it, its position or the batch size."""
    np.testing.assert_array_equal(alone.tours[0], batch.tours[1])
    np.testing.assert_array_equal(alone.best_history[0], batch.best_history[1])
    np.testing.assert_array_equal(alone.mean_history[0], batch.mean_history[1])
    within_settings = solve(open20, seeds=[5], overrides={"fixed": [100.0, 50.0, 200.0]}, **SMALL)
    np.testing.assert_array_equal(alone.tours[0], within_settings.tours[0, 0])
    np.testing.assert_array_equal(alone.best_history[0], within_settings.best_history[0, 0])


def test_same_seed_same_result(alone, open20):
    """Solving again with the same seed gives identical results."""
    again = solve(open20, seeds=[5], **SMALL)
    np.testing.assert_array_equal(alone.tours, again.tours)
    np.testing.assert_array_equal(alone.best_history, again.best_history)


def test_different_seeds_differ(batch):
    """Different seeds explore differently."""
    histories = {tuple(h) for h in batch.mean_history}
    assert len(histories) == 3


def test_elitism_best_never_rises(batch):
    """With elites carried over, the best cost never rises from one generation to the next."""
    assert (np.diff(batch.best_history, axis=-1) <= 0).all()
    assert batch.best_history.shape == (3, SMALL["generations"] + 1)


def test_new_parameter_values_do_not_recompile(open20):
    """A second call with other values of the same shapes reuses the compiled program."""
    solve(open20, seeds=1, overrides={"speed": [0.5, 1.0, 2.0]}, **SMALL)
    before = lowering_count()
    other = solve(open20, seeds=1, overrides={"speed": [0.7, 0.9, 1.1], "penalty_scale": 2.0}, **SMALL)
    assert lowering_count() == before
    assert [s["speed"] for s in other.settings] == [0.7, 0.9, 1.1]
    assert float(other.params[2].speed) == 1.1 and float(other.params[2].late_per_s) == pytest.approx(33.4)


def test_result_is_scored_by_the_oracle(batch, open20):
    """Each run's plan is the oracle's evaluation of its best tour, whose fitness matches it."""
    fm = batch.flight_map
    for k, plan in enumerate(batch.plans):
        assert penalised_cost(plan, fm.distances, batch.params[k]) == pytest.approx(
            float(batch.fitness[k]), rel=1e-5)
        assert sorted(pid for r in plan.routes for pid in r.points if pid) == list(range(1, 21))
    assert batch.cost.shape == batch.uavs.shape == (3,)
    best = batch.plan()
    assert best.routes[0].path is not None and best.cost == batch.cost.reshape(-1)[batch.best_run()]
    final = batch.best_history[:, -1:]
    assert (batch.best_history[np.arange(3), batch.converged_at] == final[:, 0]).all()
    assert (batch.best_history[np.arange(3), np.maximum(batch.converged_at - 1, 0)]
            >= final[:, 0]).all()


def test_json_document(batch):
    """to_json() has the keys of docs/cli.md; runs carry a violation count."""
    doc = batch.to_json()
    assert set(doc) >= {"best", "runs", "timing"}
    assert set(doc["timing"]) == {"compile_s", "run_s"}
    assert [r["seed"] for r in doc["runs"]] == [9, 5, 2]
    assert set(doc["runs"][0]) >= {"seed", "cost", "uavs", "distance", "violations", "converged_at"}
    assert isinstance(doc["runs"][0]["violations"], int)
    assert set(doc["best"]) >= {"cost", "costs", "uavs", "distance", "feasible", "violations", "routes"}


@pytest.mark.parametrize("split,policy", [("greedy", "no_wait"), ("optimal", "flexible")])
def test_other_variant_split_and_policy_run(open20, split, policy):
    """sga with other splits and policies runs, records the policy and returns complete plans."""
    r = solve(open20, split=split, policy=policy, seeds=2, **{**SMALL, "variant": "sga"})
    assert r.config.policy == policy and r.plans[0].policy == policy
    assert r.to_json()["config"]["policy"] == policy
    for plan in r.plans:
        assert sorted(pid for route in plan.routes for pid in route.points if pid) == list(range(1, 21))


@pytest.mark.parametrize("kwargs,words", [
    (dict(seeds=0), "seeds"),
    (dict(population=1), "population"),
    (dict(variant="ga"), "variant"),
    (dict(split="best"), "split"),
    (dict(overrides={"speeed": 1.0}), "speeed"),
    (dict(overrides={"speed": [1.0, 2.0], "fixed": [1.0, 2.0, 3.0]}), "broadcast"),
    (dict(overrides={"fleet": 2.5}), "fleet"),
])
def test_bad_arguments_are_named(open20, kwargs, words):
    """Bad arguments raise the library's own error naming the argument."""
    with pytest.raises(JaxgaError, match=words):
        solve(open20, **{**SMALL, **kwargs})


def test_a_bad_override_is_a_parameter_error(open20):
    """An override refused by name is a ParameterError that names it and `except JaxgaError`
    catches, before anything runs."""
    before = lowering_count()
    with pytest.raises(ParameterError, match="'cruise_limit'.*-5") as caught:
        solve(open20, overrides={"cruise_limit": -5.0}, **SMALL)
    assert isinstance(caught.value, jaxga.JaxgaError) and lowering_count() == before


def test_chunking_changes_no_result(batch, open20):
    """Running the generations in chunks of 3 (with a partial last chunk) or 10 is identical
    (three runs: the program of tests/test_resume.py's runs)."""
    chunked = solve(open20, seeds=[9, 5, 2], chunk=3, **SMALL)
    np.testing.assert_array_equal(batch.tours, chunked.tours)
    np.testing.assert_array_equal(batch.best_history, chunked.best_history)
    np.testing.assert_array_equal(batch.mean_history, chunked.mean_history)


def test_stopping_rules(open20):
    """A tiny time limit stops after the first chunk; patience stops stalled runs early;
    progress is reported after each chunk (two runs: the program of the progress test below)."""
    seen = []
    quick = solve(open20, seeds=[5, 0], variant="hybrid", population=30, generations=40,
                  chunk=4, time_limit=1e-9, descend=False, progress=seen.append)
    assert quick.generations_done == 4 and [u[:3] for u in seen] == [(1, 4, 40)]
    assert seen[0].runs == 2
    assert seen[0].best_cost == pytest.approx(quick.best_history[:, -1].min())
    assert quick.best_history.shape == (2, 5)
    patient = solve(open20, seeds=[5, 0], variant="hybrid", population=30, generations=400,
                    chunk=4, patience=8, descend=False)
    assert patient.generations_done < 400
    best = patient.best_history
    np.testing.assert_array_equal(best[:, -1], best[:, -9])


def test_list_of_settings(open20):
    """A list of settings overrides only what each names: service=40 sets point 1's 60 s too,
    while a speed-only setting keeps it, and an empty one keeps the scenario's values (three
    settings: the batch shape of the tests above, one compiled program)."""
    settings = [{"speed": 1.5}, {"service": 40.0}, {}]
    r = solve(open20, seeds=1, overrides=settings, **SMALL)
    assert r.batch_shape == (3, 1)
    assert float(r.params[0].service[0]) == 60.0 and float(r.params[1].service[0]) == 40.0
    assert float(r.params[1].speed) == pytest.approx(0.8)
    base = jaxga.params_from_scenario(open20)
    for name in ("speed", "service", "fixed"):
        np.testing.assert_array_equal(getattr(r.params[2], name), getattr(base, name))
    assert [rec["params"] for rec in r.runs()] == settings


def test_variants_share_one_program(open20):
    """hybrid, aga and sga differ in data only: after one of them, the others compile nothing;
    only hybrid starts from NNC tours."""
    solve(open20, seeds=[5], **SMALL)
    before = lowering_count()
    runs = {v: solve(open20, seeds=[5], **{**SMALL, "variant": v}) for v in ("aga", "sga")}
    assert lowering_count() == before
    assert runs["aga"].variant == "aga"
    assert not np.array_equal(runs["aga"].mean_history, runs["sga"].mean_history)


DESCENT_SEEDS = [0, 5, 1]
DESCENT = dict(variant="hybrid", population=60, generations=20)


@pytest.fixture(scope="module")
def descended(open20):
    return solve(open20, seeds=DESCENT_SEEDS, **DESCENT)


def test_fleet_descent_keeps_only_better_plans(descended, open20):
    """The descent's first stage is the paper's GA; later stages only ever replace a plan by a
    feasible cheaper one with fewer UAVs, and here they do for some run."""
    batch = solve(open20, seeds=DESCENT_SEEDS, descend=False, **DESCENT)
    stage = DESCENT["generations"] + 1
    np.testing.assert_array_equal(descended.best_history[:, :stage], batch.best_history)
    assert descended.stages >= 2
    assert descended.best_history.shape == (3, descended.stages * stage)
    assert (descended.cost <= batch.cost).all() and (descended.cost < batch.cost).any()
    changed = descended.cost < batch.cost
    assert descended.feasible[changed].all()
    assert (descended.uavs[changed] < batch.uavs[changed]).all()
    assert (np.diff(descended.best_history, axis=-1) <= 0).all()
    assert descended.to_json()["config"]["stages"] == descended.stages


def test_fleet_descent_does_not_depend_on_the_batch(descended, open20):
    """A run's descent stages depend on its own seed only: alone, it ends with the same plan,
    and its history is the batch's up to where the batch ran stages it sat out."""
    alone = solve(open20, seeds=[1], **DESCENT)
    np.testing.assert_array_equal(alone.tours[0], descended.tours[2])
    own = alone.best_history.shape[1]
    np.testing.assert_array_equal(alone.best_history[0], descended.best_history[2, :own])
    assert own < descended.best_history.shape[1]
    assert (descended.best_history[2, own:] == alone.best_history[0, -1]).all()


def test_a_failed_descent_attempt_is_tried_again(open20):
    """A run whose capped stage finds no better plan tries the same cap again from a fresh
    population, up to ``descent_attempts`` stages in a row: one more attempt adds one stage
    and leaves the earlier stages as they were."""
    once = solve(open20, seeds=[1], descent_attempts=1, **DESCENT)
    twice = solve(open20, seeds=[1], descent_attempts=2, **DESCENT)
    stage = DESCENT["generations"] + 1
    assert twice.stages == once.stages + 1
    np.testing.assert_array_equal(twice.best_history[:, :once.stages * stage], once.best_history)
    assert twice.cost[0] <= once.cost[0]
    assert twice.request["descent_attempts"] == 2
    with pytest.raises(JaxgaError, match="descent_attempts: must be a whole number >= 1"):
        solve(open20, seeds=[1], descent_attempts=0, **DESCENT)


def test_a_batch_that_would_not_fit_is_refused(open20, monkeypatch):
    """The compiled batch's memory, as XLA reports it, is recorded; with too little memory
    available the call is refused before running, naming the batch and the figures."""
    small = solve(open20, seeds=3, **SMALL)  # the batch shape of the tests above
    assert 0 < small.memory_bytes < 2**30
    assert small.to_json()["memory_bytes"] == small.memory_bytes
    monkeypatch.setattr("jaxga.memory.available_bytes", lambda: small.memory_bytes // 2)
    with pytest.raises(ParameterError, match=r"batch: 3 run\(s\) of population 30 need about .* "
                                             r"GiB is available; run at most 1 per call"):
        solve(open20, seeds=3, **SMALL)


@pytest.mark.parametrize("setting", [
    {"speed": 1e-3}, {"speed": 1e4}, {"late_per_s": 1e12}, {"fixed": 1e12}, {"fixed": 0.0},
    {"service": 1e-6}, {"penalty_scale": 1e-9}, {"cruise_limit": 1e-3},
    {"cruise_limit": 1e9, "hover_limit": 1e9}])
def test_extreme_parameters_stay_finite_and_agree_with_the_oracle(open20, setting):
    """Huge or tiny values give finite outputs (JSON without NaN or inf) whose fitness is the
    oracle's penalised cost to float32 precision."""
    import json

    # (three seeds: a batch shape of tests/test_distributed.py's, one program for both)
    r = solve(open20, seeds=3, variant="hybrid", population=20, generations=3, overrides=setting,
              descend=False)
    plan = r.plans[0]
    assert penalised_cost(plan, r.flight_map.distances, r.params[0]) == pytest.approx(
        float(r.fitness.reshape(-1)[0]), rel=1e-5)
    assert np.isfinite(r.best_history).all() and np.isfinite(r.mean_history).all()
    json.dumps(r.to_json(), allow_nan=False)


def test_values_beyond_float32_are_refused(open20):
    """A parameter beyond the engine's range is refused, named, before anything runs."""
    with pytest.raises(ParameterError, match="late_per_s.*float32"):
        solve(open20, seeds=1, overrides={"late_per_s": 1e40}, **SMALL)


def test_progress_reports_only_kept_or_trying_runs(open20):
    """During fleet-descent stages, the best cost reported never drops below what the
    result ends with: runs sitting a stage out are not counted."""
    seen = []
    r = solve(open20, seeds=[0, 1], variant="hybrid", population=30, generations=8, chunk=4,
              progress=seen.append)
    assert r.stages >= 2 and {u.stage for u in seen} == set(range(1, r.stages + 1))
    final = r.best_history[..., -1].min()
    assert min(u.best_cost for u in seen) >= final - 1e-3 * abs(final)
