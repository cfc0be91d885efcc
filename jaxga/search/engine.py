"""The memetic engine of one run: hybrid genetic search with education (Vidal et al. 2012).

Generation 0 is a small population of tours (NNC-built for a share of it, the rest random),
each split into routes by Prins' optimal split and educated by the local search, by the
generations' own program (:func:`advance` from ``done = -births``), ``children`` tours at a
time, so that the education, most of the program, compiles once. Each
generation: ``children`` pairs of parents by binary tournament, one OX child per pair, each
child split and educated, then survivor selection by HGS's biased fitness: the rank of an
individual's penalised cost plus, weighted by the share of non-elite survivors, the rank of
its diversity (its mean broken-pairs distance to its closest others), so that clones and
near-clones of good solutions give way to different ones (Vidal et al. 2012, section 3.4;
the best solution always survives). A run whose best stalls for ``search.restart``
generations restarts from fresh educated tours and its best. A solution is
kept both as its routes (R, L) and as their giant tour, the chromosome of the crossover.

The interface is that of :mod:`jaxga.ga.engine` (``init``, ``step``, ``advance``, ``births``,
``best_so_far``; the same :class:`~jaxga.ga.engine.Chunk`); the engine's own static options
are ``config.search`` (a :class:`~jaxga.search.config.SearchConfig`). Everything here is one run;
the PRNG key travels in the state, so a run is the same alone or in a vmapped batch and
however its generations are chunked.
"""

from __future__ import annotations

import chex
import jax
import jax.numpy as jnp

from ..ga.crossover import order_crossover
from ..ga.decode import split_optimal
from ..ga.engine import Chunk
from ..ga.instance import Instance
from ..ga.loops import varying
from ..ga.nnc import nnc_tour
from ..ga.selection import tournament
from ..params import Config, GAParams
from .config import SearchConfig
from .eject import eject_smallest
from .local_search import local_search
from .neighbours import neighbours
from .routes import from_split, lengths, to_tour

# HGS's defaults: individuals whose diversity counts (nClosest) and elites (nbElite).
CLOSEST = 3
ELITES = 4


@chex.dataclass(frozen=True)
class MemeticState:
    """The educated population of one run between generations."""

    population: jax.Array  # (N, n) int32 giant tours, permutations of 0..n-1
    routes: jax.Array      # (N, R, L) int32 each tour's routes (node indices, 0: empty)
    cost: jax.Array        # (N,) float32 penalised cost of each solution, yuan
    stalled: jax.Array     # () int32 generations since the best cost last fell (or a restart)
    key: jax.Array         # PRNG key of the next generation


def educate(tours: jax.Array, inst: Instance, config: Config, search: SearchConfig):
    """Split each tour (B, n) optimally and improve its routes by local search; with
    ``search.eject``, then empty the smallest route of that local optimum
    (:func:`jaxga.search.eject.eject_smallest`), search again with no more routes than are
    left, and keep the better. The second search is skipped where the local optimum is
    feasible and the ejection left fewer UAVs than ``inst.fleet_floor``: every such plan is
    infeasible (by the float64 bound; one feasible only within the float32 slack of the
    GA's timing would be infeasible to the oracle too), so it costs more than the one at
    hand (a vmapped search whose children all skip runs no iteration).

    Returns:
        ((B, n) int32 the tours of the educated routes, (B, R, L) int32 routes, (B,) costs).
    """
    n = inst.n
    slots = search.slots(n, config.max_route_points)
    near = neighbours(inst, search.neighbours)

    def improve(routes, max_routes=config.max_routes, active=True):
        return local_search(routes, inst, near, config.policy, max_routes,
                            search.max_moves, search.screen, search.wide_for(config.policy),
                            active)

    def one(tour):
        split = split_optimal(tour, inst, config.policy, config.max_routes, max_points=slots)
        routes = from_split(tour, split.starts, config.max_routes + 1, slots)
        if not search.eject:
            better = improve(routes)
            return to_tour(better.routes, n)[0], better.routes, better.cost

        def phase(best, ejecting):  # one trace of the local search serves both passes
            start = jax.lax.cond(ejecting, lambda r: eject_smallest(r, inst, config.policy),
                                 lambda r: r, best[0])
            fleet = jnp.where(ejecting, (lengths(start) > 0).sum(), config.max_routes)
            # (An ejection that found no room elsewhere keeps the fleet, and is searched.)
            futile = ejecting & (best[1] < inst.weight) & (
                False if inst.fleet_floor is None else fleet < inst.fleet_floor)
            better = improve(start, fleet, ~futile)
            taken = ~futile & (better.cost < best[1])
            return (jnp.where(taken, better.routes, best[0]),
                    jnp.where(taken, better.cost, best[1])), None

        first = (routes, varying(jnp.asarray(jnp.inf, jnp.float32), routes))
        (routes, cost), _ = jax.lax.scan(phase, first, jnp.array([False, True]))
        return to_tour(routes, n)[0], routes, cost

    return jax.vmap(one)(tours)


def starting_tours(k_nnc: jax.Array, k_random: jax.Array, inst: Instance, ga: GAParams,
                   policy: str, count: int, seeded: int) -> jax.Array:
    """``count`` random tours (count, n), the first ``seeded`` NNC-built when ``ga.nnc_init``
    (the first the plain rule, the others randomised)."""
    tours = jax.vmap(lambda k: jax.random.permutation(k, inst.n).astype(jnp.int32))(
        jax.random.split(k_random, count))
    if seeded:
        built = jax.vmap(lambda k, r: nnc_tour(k, inst, ga, policy, r))(
            jax.random.split(k_nnc, seeded), jnp.arange(seeded) > 0)
        tours = tours.at[:seeded].set(jnp.where(ga.nnc_init, built, tours[:seeded]))
    return tours


def births(config: Config) -> int:
    """Education blocks of generation 0: the population is educated ``children`` tours at a
    time by the generation's own education (:func:`advance` with ``done < 0``), so that one
    compiled education serves both."""
    search = config.search
    return -(-search.population // search.children)


def init(key: jax.Array, inst: Instance, ga: GAParams, config: Config,
         initial: jax.Array | None = None) -> MemeticState:
    """Generation 0, not yet educated: :func:`starting_tours` (``search.seeded()`` of them
    NNC-built), the warm-start tours ``initial`` (M, n) int32, if any, in the last M places;
    every cost infinite until :func:`advance` educates them (``done`` from ``-births``)."""
    search = config.search
    k_nnc, k_random, k_next = jax.random.split(key, 3)
    size = search.population
    tours = starting_tours(k_nnc, k_random, inst, ga, config.policy, size, search.seeded())
    if initial is not None and initial.shape[0]:
        tours = tours.at[size - initial.shape[0]:].set(initial)
    slots = search.slots(inst.n, config.max_route_points)
    return MemeticState(population=tours,
                        routes=jnp.zeros((size, config.max_routes + 1, slots), jnp.int32),
                        cost=jnp.full(size, jnp.inf, jnp.float32),
                        stalled=jnp.zeros((), jnp.int32), key=k_next)


def successors(routes: jax.Array, n: int) -> jax.Array:
    """(n + 1,) int32 each node's successor in a solution (R, L) (0: the depot); entry 0 is
    unused."""
    following = jnp.concatenate([routes[:, 1:], jnp.zeros_like(routes[:, :1])], axis=1)
    target = jnp.where(routes > 0, routes, n + 1).ravel()
    return jnp.zeros(n + 1, jnp.int32).at[target].set(following.ravel(), mode="drop")


def broken_pairs(succ: jax.Array) -> jax.Array:
    """(M, M) int32 broken-pairs distance of M solutions given by their successors
    (M, n + 1): the number of points whose successor differs (a count, so that sums of
    distances are exact in any order)."""
    return (succ[:, None, 1:] != succ[None, :, 1:]).sum(axis=-1, dtype=jnp.int32)


def survivors(cost: jax.Array, succ: jax.Array, size: int) -> jax.Array:
    """Indices (size,) of the ``size`` individuals of least biased fitness among M, the best
    one first.

    Args:
        cost: (M,) penalised costs.
        succ: (M, n + 1) int32 successors of each solution (:func:`successors`).
        size: survivors (static).
    """
    m, n = cost.shape[0], succ.shape[1] - 1
    distance = broken_pairs(succ) + jnp.eye(m, dtype=jnp.int32) * (n + 1)  # never one's own
    closest = -jax.lax.top_k(-distance, min(CLOSEST, m - 1))[0]
    diversity = closest.sum(axis=1)  # the mean's order, exactly
    rank = lambda x: jnp.argsort(jnp.argsort(x, stable=True), stable=True)  # noqa: E731
    biased = rank(cost) + (1.0 - min(ELITES, size) / size) * rank(-diversity)
    biased = jnp.where(jnp.arange(m) == jnp.argmin(cost), -1.0, biased)
    return jnp.argsort(biased, stable=True)[:size]


def candidate_cost(population_cost: jax.Array, children_cost: jax.Array,
                   restart: jax.Array) -> jax.Array:
    """(N + C,) the costs survivor selection ranks the population (N,) and its children (C,)
    by: their own, except on a restart, when every member of the population but its best
    ranks last (infinite), so that it survives only if the children are too few."""
    merged = jnp.concatenate([population_cost, children_cost])
    index = jnp.arange(merged.shape[0])
    dropped = restart & (index < population_cost.shape[0]) & (index != jnp.argmin(population_cost))
    return jnp.where(dropped, jnp.inf, merged)


def _children(state: MemeticState, inst: Instance, ga: GAParams, config: Config):
    """A generation's tours to educate (C, n): OX children of tournament parents, or fresh
    :func:`starting_tours` on a restart; whether it is one, and the next key."""
    search = config.search
    key, k_select, k_cross, k_nnc, k_random = jax.random.split(state.key, 5)
    parents = tournament(k_select, state.cost, 2 * search.children, 2).reshape(-1, 2)
    children = jax.vmap(order_crossover)(jax.random.split(k_cross, search.children),
                                         state.population[parents[:, 0]],
                                         state.population[parents[:, 1]])
    restart = jnp.zeros((), bool)
    if search.restart is not None:
        restart = state.stalled >= search.restart
        fresh = starting_tours(k_nnc, k_random, inst, ga, config.policy, search.children,
                               min(search.seeded(), search.children))
        children = jnp.where(restart, fresh, children)
    return children, restart, key


def _select(state: MemeticState, tours, routes, cost, restart, key, inst: Instance,
            config: Config) -> MemeticState:
    """The survivors of the population and its educated children."""
    merged_cost = jnp.concatenate([state.cost, cost])
    merged_routes = jnp.concatenate([state.routes, routes])
    succ = jax.vmap(lambda r: successors(r, inst.n))(merged_routes)
    keep = survivors(candidate_cost(state.cost, cost, restart), succ, config.search.population)
    improved = cost.min() < state.cost.min()
    return MemeticState(population=jnp.concatenate([state.population, tours])[keep],
                        routes=merged_routes[keep], cost=merged_cost[keep],
                        stalled=jnp.where(improved | restart, 0, state.stalled + 1), key=key)


def step(state: MemeticState, inst: Instance, ga: GAParams, config: Config,
         block: jax.Array) -> MemeticState:
    """One generation (``block`` -1), or the education of generation 0's tours
    ``block * children`` on (:func:`births`); ``block`` is () int32, not batched.

    A run whose best has not improved for ``search.restart`` generations restarts instead:
    its children are fresh :func:`starting_tours`, and only they and the best solution may
    survive (HGS's restart; under ``vmap`` both kinds of children cost the same, so the
    fresh ones replace the OX children rather than add to them). Both kinds of step share
    one trace of the education, which is most of the program."""
    search = config.search
    birth = block >= 0
    places = block * search.children + jnp.arange(search.children)

    def unborn(state):
        return (state.population[places % search.population], jnp.zeros((), bool), state.key)

    tours, restart, key = jax.lax.cond(
        birth, unborn, lambda s: _children(s, inst, ga, config), state)
    tours, routes, cost = educate(tours, inst, config, search)

    def place(state):
        put = lambda a, b: a.at[places].set(b, mode="drop")  # noqa: E731
        return state.replace(population=put(state.population, tours),
                             routes=put(state.routes, routes), cost=put(state.cost, cost))

    return jax.lax.cond(birth, place, lambda s: _select(s, tours, routes, cost, restart, key,
                                                         inst, config), state)


def best_so_far(state: MemeticState, inst: Instance, config: Config):
    """(tour (n,), route starts (n,), penalised cost ()) of the population's best solution;
    the starts mark its own routes, so no split is needed."""
    del config
    winner = jnp.argmin(state.cost)
    tour, starts = to_tour(state.routes[winner], inst.n)
    return tour, starts, state.cost[winner]


def advance(state: MemeticState, done: jax.Array, inst: Instance, ga: GAParams, config: Config,
            length: int) -> tuple[MemeticState, Chunk]:
    """Up to ``length`` more generations, stopping at ``config.generations`` in all; with
    ``done`` < 0 (from ``-births(config)``), the education of generation 0 instead, block by
    block, and nothing after it.

    Args:
        done: () int32 generations already run (not batched, so that under ``vmap`` the stop
            stays a real branch).
        length: generations per chunk (static).
    """
    first = births(config)

    def generation(state, index):
        g = done + index
        active = jnp.where(done < 0, g < 0, g < config.generations)
        state = jax.lax.cond(active, lambda s: step(s, inst, ga, config,
                                                    jnp.where(g < 0, g + first, -1)),
                             lambda s: s, state)
        return state, (state.cost.min(), state.cost.mean())

    state, (best, mean) = jax.lax.scan(generation, state, jnp.arange(length))
    return state, Chunk(best, mean, *best_so_far(state, inst, config))
