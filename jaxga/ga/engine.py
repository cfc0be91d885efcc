"""The GA of one run: initial population, generation step, and the run loop (docs/algorithm.md).

Each generation: tournament selection of parent pairs, OX crossover with rate pc, one swap
mutation per child with rate pm (both adaptive by formula (15), or fixed for ``sga``), the
children decoded by the route split, and the best ``elites`` of the old population carried
over (generation gap GGAP). ``lax.scan`` runs the generations; best and mean penalised cost
are recorded per generation, generation 0 being the initial population.

Everything here is one run; :mod:`jaxga.solve` vmaps it over runs and drives the chunks of
generations from the host (progress, time limits), which changes no result: the PRNG key
travels in the state.
"""

from __future__ import annotations

from typing import NamedTuple

import chex
import jax
import jax.numpy as jnp

from ..params import Config, GAParams
from .adaptive import adaptive_rate
from .crossover import order_crossover
from .decode import decode
from .instance import Instance, finished
from .mutation import swap_mutation
from .nnc import nnc_tour
from .selection import tournament


@chex.dataclass(frozen=True)
class GAState:
    """The population of one run between generations."""

    population: jax.Array  # (N, n) int32 tours, permutations of 0..n-1
    cost: jax.Array        # (N,) float32 penalised cost of each tour
    record: jax.Array      # () float32 the least cost so far (without elites it may be gone)
    unimproved: jax.Array  # () int32 generations since the record last fell
    key: jax.Array         # PRNG key of the next generation


class Chunk(NamedTuple):
    """What one run reports after a chunk of generations."""

    best: jax.Array          # (C,) best penalised cost after each generation of the chunk
    mean: jax.Array          # (C,) mean penalised cost after each generation
    tour: jax.Array          # (n,) int32 best tour so far
    starts: jax.Array        # (n,) bool route starts of that tour's split
    cost: jax.Array          # () its penalised cost


def _fitness(tours, inst: Instance, config: Config):
    """Penalised costs (N,) of tours (N, n), ``config.decode_tile`` tours per pass."""
    def one(tour):
        return decode(tour, inst, split=config.split, policy=config.policy,
                      max_routes=config.max_routes, with_routes=False,
                      max_points=config.max_route_points).cost

    if config.decode_tile is None or config.decode_tile >= tours.shape[0]:
        return jax.vmap(one)(tours)
    return jax.lax.map(one, tours, batch_size=config.decode_tile)


def init(key: jax.Array, inst: Instance, ga: GAParams, config: Config,
         initial: jax.Array | None = None) -> GAState:
    """Generation 0: random tours; with ``ga.nnc_init``, the first ``config.seeded`` are NNC
    tours instead (the first one the plain rule, the others randomised); the warm-start tours
    ``initial`` (M, n) int32, if any, take the last M places."""
    k_nnc, k_random, k_next = jax.random.split(key, 3)
    n, size = inst.n, config.population
    population = jax.vmap(lambda k: jax.random.permutation(k, n).astype(jnp.int32))(
        jax.random.split(k_random, size))
    if config.seeded:
        seeded = jax.vmap(lambda k, r: nnc_tour(k, inst, ga, config.policy, r))(
            jax.random.split(k_nnc, config.seeded), jnp.arange(config.seeded) > 0)
        head = jnp.where(ga.nnc_init, seeded, population[: config.seeded])
        population = population.at[: config.seeded].set(head)
    if initial is not None and initial.shape[0]:
        population = population.at[size - initial.shape[0]:].set(initial)
    cost = _fitness(population, inst, config)
    return GAState(population=population, cost=cost, record=cost.min(),
                   unimproved=jnp.zeros((), jnp.int32), key=k_next)


def step(state: GAState, inst: Instance, ga: GAParams, config: Config) -> GAState:
    """One generation."""
    key, k_select, k_cross, k_do_cross, k_mutate, k_do_mutate = jax.random.split(state.key, 6)
    pairs = (config.offspring + 1) // 2
    fitness = -state.cost
    f_max, f_avg = fitness.max(), fitness.mean()

    parents = tournament(k_select, state.cost, 2 * pairs, config.tournament).reshape(pairs, 2)
    p1, p2 = state.population[parents[:, 0]], state.population[parents[:, 1]]
    f1, f2 = fitness[parents[:, 0]], fitness[parents[:, 1]]
    pc = jnp.where(ga.adaptive, adaptive_rate(jnp.maximum(f1, f2), f_max, f_avg,
                                              ga.crossover_high, ga.crossover_low),
                   ga.crossover_fixed)
    cross = jax.random.uniform(k_do_cross, (pairs,)) < pc
    keys = jax.random.split(k_cross, (pairs, 2))
    c1 = jnp.where(cross[:, None], jax.vmap(order_crossover)(keys[:, 0], p1, p2), p1)
    c2 = jnp.where(cross[:, None], jax.vmap(order_crossover)(keys[:, 1], p2, p1), p2)
    children = jnp.stack([c1, c2], axis=1).reshape(2 * pairs, -1)[: config.offspring]
    origin = jnp.stack([f1, f2], axis=1).reshape(-1)[: config.offspring]

    pm = jnp.where(ga.adaptive, adaptive_rate(origin, f_max, f_avg, ga.mutation_high,
                                              ga.mutation_low), ga.mutation_fixed)
    mutate = jax.random.uniform(k_do_mutate, (config.offspring,)) < pm
    mutated = jax.vmap(swap_mutation)(jax.random.split(k_mutate, config.offspring), children)
    children = jnp.where(mutate[:, None], mutated, children)

    # top-k ranks equal costs by index, as a stable sort would, at a fraction of its time.
    elite = jax.lax.top_k(-state.cost, config.elites)[1]
    cost = jnp.concatenate([state.cost[elite], _fitness(children, inst, config)])
    return GAState(
        population=jnp.concatenate([state.population[elite], children]),
        cost=cost,
        record=jnp.minimum(state.record, cost.min()),
        unimproved=jnp.where(cost.min() < state.record, 0, state.unimproved + 1),
        key=key,
    )


def best_so_far(state: GAState, inst: Instance, config: Config):
    """(tour, route starts, penalised cost) of the population's best individual."""
    winner = jnp.argmin(state.cost)
    tour = state.population[winner]
    decoded = decode(tour, inst, split=config.split, policy=config.policy,
                     max_routes=config.max_routes, max_points=config.max_route_points)
    return tour, decoded.starts, state.cost[winner]


def births(config: Config) -> int:
    """Blocks of generation 0 that :func:`advance` builds: none, :func:`init` decodes it."""
    del config
    return 0


def advance(state: GAState, done: jax.Array, end: jax.Array, inst: Instance, ga: GAParams,
            config: Config, length: int) -> tuple[GAState, Chunk]:
    """Up to ``length`` more generations, stopping at ``end`` generations in all or once
    the run holds its target or has run out of patience (:func:`~jaxga.ga.instance.finished`);
    the chunk's report of each generation's best and mean.

    Args:
        done: () int32 generations already run; the same for every run of a batch, so that
            under ``vmap`` the stop stays a real branch.
        end: () int32 the run's generations in all (``config.generations``, traced: runs of
            other lengths share the program).
        length: generations per chunk (static).
    """
    def generation(state, index):
        stepped = jax.lax.cond(done + index < end,
                               lambda s: step(s, inst, ga, config), lambda s: s, state)
        if inst.target is not None or inst.patience is not None:
            # a select: under vmap a run's own branch would run both sides anyway
            held = finished(state.cost, state.unimproved, inst)
            stepped = jax.tree.map(lambda a, b: jnp.where(held, a, b), state, stepped)
        return stepped, (stepped.cost.min(), stepped.cost.mean())

    state, (best, mean) = jax.lax.scan(generation, state, jnp.arange(length))
    return state, Chunk(best, mean, *best_so_far(state, inst, config))
