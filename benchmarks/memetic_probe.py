"""How fast the memetic engine reaches a known optimum: seeds vmapped, one generation per call.

    python benchmarks/memetic_probe.py --policy wait --target 302.2325 --seeds 10

Each generation's best plan of every seed is re-scored by the float64 oracle; the script
prints, per generation, the run time so far (compilation excluded) and how many seeds hold a
plan within 0.0005 yuan of the target.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

import jaxga
from jaxga.evaluate import evaluate_indices
from jaxga.ga.decode import routes_of
from jaxga.ga.instance import make_instance
from jaxga.params import Config, params_from_scenario, variant_ga_params
from jaxga.search import engine
from jaxga.search.config import SearchConfig
from jaxga.solve import run_key


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenario", default="factory20-open", help="a name or a TOML file")
    parser.add_argument("--policy", default="wait")
    parser.add_argument("--max-routes", type=int, default=5)
    parser.add_argument("--target", type=float, default=None)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--generations", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=60.0)
    for field in dataclasses.fields(SearchConfig):
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=int, default=None)
    args = parser.parse_args()

    scenario = jaxga.load_scenario(args.scenario)
    distances = jaxga.flight_map(scenario).distances
    params = params_from_scenario(scenario)
    ga = variant_ga_params("hybrid")
    config = Config(policy=args.policy, generations=10**6, max_routes=args.max_routes)
    search = SearchConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(SearchConfig)
                             if getattr(args, f.name) is not None})
    keys = jax.vmap(run_key)(jnp.arange(args.seeds))

    def start(key):
        return engine.init(key, make_instance(distances, params), ga, config, search)

    def advance(state):
        return engine.advance(state, jnp.zeros((), jnp.int32), make_instance(distances, params),
                              ga, config, 1, search)

    t = time.perf_counter()
    init = jax.jit(jax.vmap(start)).lower(keys).compile()
    shapes = jax.eval_shape(jax.vmap(start), keys)
    step = jax.jit(jax.vmap(advance)).lower(shapes).compile()
    print(f"{search}\ncompiled in {time.perf_counter() - t:.1f} s")

    def scores(chunk):
        return [evaluate_indices(distances, params, routes_of(t, s), policy=args.policy,
                                 ids=scenario.node_ids) for t, s in zip(chunk.tour, chunk.starts)]

    t = time.perf_counter()
    state = jax.block_until_ready(init(keys))
    elapsed = time.perf_counter() - t
    print(f"generation 0 in {elapsed:.1f} s, best {float(state.cost.min()):.4f}")
    for generation in range(1, args.generations + 1):
        t = time.perf_counter()
        state, chunk = jax.block_until_ready(step(state))
        elapsed += time.perf_counter() - t
        plans = scores(chunk)
        costs = np.array([p.cost if p.feasible else np.inf for p in plans])
        hits = int((np.abs(costs - args.target) < 5e-4).sum()) if args.target else 0
        print(f"gen {generation:3d}  {elapsed:6.1f} s  best {costs.min():.4f}  median "
              f"{np.median(costs):.4f}  uavs {[p.uavs for p in plans]}  at target {hits}",
              flush=True)
        if (args.target and hits == args.seeds) or elapsed > args.seconds:
            break


if __name__ == "__main__":
    main()
