"""Where a generation's time goes: each part of the GA step timed alone, per policy and split.

On factory20-open, population 300, a batch of ``--runs`` runs on one XLA host device: the
whole generation (``engine.step``), the decode of its children alone (the fitness), and the
operators alone (tournament, OX crossover, swap mutation, elitism); the decode both as one pass
over all the batch's tours and in cache-sized tiles (``Config.decode_tile``, as solve() runs it). Each is jitted and vmapped
over runs as in the engine, run ``--repeats`` times after a warm-up; the best time counts.
Run: ``python benchmarks/profile_step.py [--runs 160] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("JAXGA_HOST_DEVICES", "1")

import jaxga  # noqa: E402  (first: it sets up the host devices before JAX starts)
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from common import write_result  # noqa: E402
from jaxga.ga import engine  # noqa: E402
from jaxga.ga.crossover import order_crossover  # noqa: E402
from jaxga.ga.decode import tile_size  # noqa: E402
from jaxga.ga.instance import make_instance  # noqa: E402
from jaxga.ga.mutation import swap_mutation  # noqa: E402
from jaxga.ga.selection import tournament  # noqa: E402
from jaxga.params import Config, params_from_scenario, variant_ga_params  # noqa: E402

CASES = [("wait", "optimal"), ("wait", "greedy"), ("flexible", "optimal"), ("flexible", "greedy")]


def best_time(function, args, repeats: int) -> float:
    """Least wall seconds of ``function(*args)`` over ``repeats`` calls, after a warm-up."""
    jax.block_until_ready(function(*args))
    times = []
    for _ in range(repeats):
        clock = time.perf_counter()
        jax.block_until_ready(function(*args))
        times.append(time.perf_counter() - clock)
    return min(times)


def operators(key, population, cost, config: Config):
    """Selection, crossover, mutation and elitism of one generation, without the decode."""
    k_select, k_cross, k_mutate = jax.random.split(key, 3)
    pairs = (config.offspring + 1) // 2
    parents = tournament(k_select, cost, 2 * pairs, config.tournament).reshape(pairs, 2)
    keys = jax.random.split(k_cross, pairs)
    children = jax.vmap(order_crossover)(keys, population[parents[:, 0]], population[parents[:, 1]])
    mutated = jax.vmap(swap_mutation)(jax.random.split(k_mutate, pairs), children)
    elite = jnp.argsort(cost, stable=True)[: config.elites]
    return jnp.concatenate([population[elite], mutated])


def measure(policy: str, split: str, runs: int, repeats: int, distances, params,
            tiled: bool) -> dict:
    """The three timings of one policy and split; ``tiled``: the children decoded in tiles as
    :func:`jaxga.solve` lays them out on CPU (else all at once, as before the tiling)."""
    config = Config(policy=policy, split=split, max_routes=5)
    if tiled:
        config = dataclasses.replace(config, decode_tile=tile_size(config, distances.shape[0] - 1,
                                                                  runs))
    ga = jax.tree.map(jnp.asarray, variant_ga_params("hybrid"))
    batched = jax.tree.map(lambda x: jnp.broadcast_to(jnp.asarray(x, jnp.float32),
                                                      (runs, *np.shape(x))), params)
    keys = jax.random.split(jax.random.key(0), runs)
    states = jax.jit(jax.vmap(lambda k, p: engine.init(k, make_instance(distances, p), ga,
                                                       config)))(keys, batched)
    step = jax.jit(jax.vmap(lambda s, p: engine.step(s, make_instance(distances, p), ga, config)))
    children = states.population[:, : config.offspring]
    fitness = jax.jit(jax.vmap(lambda t, p: engine._fitness(t, make_instance(distances, p),
                                                            config)))
    ops = jax.jit(jax.vmap(lambda k, pop, c: operators(k, pop, c, config)))
    record = {
        "policy": policy, "split": split, "runs": runs, "decode_tile": config.decode_tile,
        "step_s": best_time(step, (states, batched), repeats),
        "decode_s": best_time(fitness, (children, batched), repeats),
        "operators_s": best_time(ops, (keys, states.population, states.cost), repeats),
    }
    record["decode_share"] = record["decode_s"] / record["step_s"]
    record["evaluations_per_s"] = runs * config.offspring / record["step_s"]
    print(record, flush=True)
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=160)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = jaxga.load_scenario("factory20-open")
    distances = jnp.asarray(jaxga.flight_map(scenario).distances, jnp.float32)
    params = params_from_scenario(scenario)
    records = [measure(policy, split, args.runs if policy == "wait" else max(args.runs // 16, 1),
                       args.repeats, distances, params, tiled)
               for policy, split in CASES for tiled in (False, True)]
    path = write_result("profile_step", {"scenario": "factory20-open", "population": 300,
                                         "cases": records})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
