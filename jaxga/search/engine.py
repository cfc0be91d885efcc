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
With ``search.infeasible``, a run also keeps infeasible individuals, educated under a
penalty that adapts per run (:mod:`jaxga.search.penalty`), and survivors are chosen per
kind (:func:`jaxga.search.survivors.grouped_survivors`; HGS's two subpopulations, Vidal et
al. 2012, section 3.5).

The interface is that of :mod:`jaxga.ga.engine` (``init``, ``step``, ``advance``, ``births``,
``best_so_far``; the same :class:`~jaxga.ga.engine.Chunk`); the engine's own static options
are ``config.search`` (a :class:`~jaxga.search.config.SearchConfig`). Everything here is one run;
the PRNG key travels in the state, so a run is the same alone or in a vmapped batch and
however its generations are chunked.
"""

from __future__ import annotations

from typing import NamedTuple

import chex
import jax
import jax.numpy as jnp

from ..ga.crossover import order_crossover
from ..ga.decode import split_optimal
from ..ga.engine import Chunk
from ..ga.instance import Instance, finished
from ..ga.loops import varying
from ..ga.nnc import nnc_tour
from ..ga.selection import tournament
from ..params import Config, GAParams
from .config import SearchConfig
from .eject import eject_smallest
from .local_search import local_search
from .neighbours import neighbours
from .penalty import feasible, initial_penalty, relaxed, terms, updated_penalty, violation
from .pool import removal_start
from .routes import from_split, lengths, to_tour
from .survivors import candidate_cost, grouped_survivors, rank, successors, survivors


@chex.dataclass(frozen=True)
class MemeticState:
    """The educated population of one run between generations: ``search.kept()``
    individuals, with an infeasible subpopulation the feasible ones first."""

    population: jax.Array  # (N, n) int32 giant tours, permutations of 0..n-1
    routes: jax.Array      # (N, R, L) int32 each tour's routes (node indices, 0: empty)
    cost: jax.Array        # (N,) float32 penalised cost of each solution, yuan
    # (N,) float32 the relaxed cost without infeasibility, yuan, and the violations in the
    # relaxed units (0: feasible; jaxga.search.penalty.terms), by which infeasible
    # individuals rank (zeros without an infeasible subpopulation)
    objective: jax.Array
    violation: jax.Array
    penalty: jax.Array     # () float32 yuan per violation in the education (see educate)
    stalled: jax.Array     # () int32 generations since the best cost last fell (or a restart)
    unimproved: jax.Array  # () int32 generations since the best cost last fell
    key: jax.Array         # PRNG key of the next generation


class Brood(NamedTuple):
    """Educated children: B, or with an infeasible subpopulation 2 B (each child's relaxed
    local optimum, then its repair, absent, with an infinite cost, where the first is
    feasible)."""

    tours: jax.Array      # (B', n) int32 giant tours of the routes
    routes: jax.Array     # (B', R, L) int32
    cost: jax.Array       # (B',) float32 penalised cost, yuan
    objective: jax.Array  # (B',) float32 see MemeticState
    violation: jax.Array  # (B',) float32 see MemeticState


def educate(tours: jax.Array, inst: Instance, config: Config, search: SearchConfig,
            penalty: jax.Array, given: tuple[jax.Array, jax.Array] | None = None) -> Brood:
    """Split each tour (B, n) optimally and improve its routes by local search; with
    ``search.eject``, then empty the smallest route of that local optimum
    (:func:`jaxga.search.eject.eject_smallest`), search again with no more routes than are
    left, and keep the better. The second search is skipped where the ejection left fewer
    UAVs than ``inst.fleet_floor`` and the local optimum is feasible (or, with an infeasible
    subpopulation, whatever it is): every such plan is infeasible (by the float64 bound; one
    feasible only within the float32 slack of the GA's timing would be infeasible to the
    oracle too), so it cannot pay, nor lead to a feasible plan of its fleet (a search
    whose children all skip runs no iteration).

    ``given`` (starts (B, R, L), whether given (B,)): where given, a child's search starts
    from those routes instead of its tour's split and keeps within their fleet (the child
    by route removal, :func:`jaxga.search.pool.removal_start`); a child past the
    generation's ``children`` that is not given is absent (an infinite cost).

    With an infeasible subpopulation (``search.infeasible``), the split and both searches
    price infeasibility at ``penalty`` (:func:`jaxga.search.penalty.relaxed`), and a local
    optimum that is infeasible is searched once more under the full penalty, its repair
    (HGS's).
    """
    n = inst.n
    slots = search.slots(n, config.max_route_points)
    near = neighbours(inst, search.neighbours)
    loose = relaxed(inst, penalty, config.policy) if search.infeasible else inst
    kinds = [(False, False)] + [(True, False)] * search.eject + [(False, True)] * (
        search.infeasible > 0)

    def improve(routes, at, max_routes, active=True, max_moves=search.max_moves):
        return local_search(routes, at, near, config.policy, max_routes,
                            max_moves, search.screen, search.wide_for(config.policy),
                            active, search.rounds, search.lanes)

    def start_of(tour, start=None, is_given=False):
        """A child's routes and the most it may use: its tour's split, or a given start."""
        split = split_optimal(tour, loose, config.policy, config.max_routes, max_points=slots)
        routes = from_split(tour, split.starts, config.max_routes + 1, slots)
        if start is None:
            return routes, jnp.int32(config.max_routes)
        return (jnp.where(is_given, start, routes),
                jnp.where(is_given, (lengths(start) > 0).sum(), config.max_routes))

    routes, cap = jax.vmap(start_of)(tours, *(given or ()))

    def phase(best, kind):  # one trace of the local search serves every pass
        ejecting, repairing = kind
        at = loose._replace(weight=jnp.where(repairing, inst.weight, loose.weight),
                            horizon=jnp.where(repairing, inst.horizon, loose.horizon))
        if loose.warp is not None:
            at = at._replace(warp=loose.warp & ~repairing)
        start = jax.lax.cond(ejecting, jax.vmap(lambda r: eject_smallest(r, at, config.policy)),
                             lambda r: r, best[0])
        # (An ejection that found no room elsewhere keeps the fleet, and is searched; a
        # repair keeps the fleet of the local optimum, not to undo a UAV fewer.)
        fleet = jnp.where(ejecting | repairing, (start > 0).any(axis=2).sum(axis=1), cap)
        can_pay = True if search.infeasible else best[1] < inst.weight
        idle = ejecting & can_pay & (inst.fleet_floor is not None and fleet < inst.fleet_floor)
        if search.infeasible:
            broken = ~feasible(jax.vmap(lambda r: violation(r, inst, config.policy)[1])(best[0]))
            idle = idle | (repairing & ~broken)
        better = improve(start, at, fleet, ~idle,
                         jnp.where(ejecting, search.eject_cap(), search.max_moves))
        taken = ~idle & ~repairing & (better.cost < best[1])
        return (jnp.where(taken[:, None, None], better.routes, best[0]),
                jnp.where(taken, better.cost, best[1])), better.routes

    if len(kinds) == 1:
        better = improve(routes, inst, cap)
        educated = better.routes, better.cost
    else:
        first = (routes, varying(jnp.full(tours.shape[0], jnp.inf, jnp.float32), routes))
        educated, searched = jax.lax.scan(phase, first, jnp.array(kinds))
        if search.infeasible:
            educated = educated[0], searched[-1]

    def tours_of(routes):
        return jax.vmap(lambda r: to_tour(r, n)[0])(routes)

    def brood(routes):
        parts = jax.vmap(lambda r: terms(r, inst, config.policy))(routes)
        return Brood(tours_of(routes), routes, parts.full, parts.objective, parts.violation)

    # A child past the generation's own whose start is not given is absent.
    absent = (False if given is None
              else (jnp.arange(tours.shape[0]) >= search.children) & ~given[1])
    if not search.infeasible:
        routes, cost = educated
        zeros = jnp.zeros_like(cost)
        return Brood(tours_of(routes), routes, jnp.where(absent, jnp.inf, cost), zeros, zeros)
    local, repaired = educated
    local, repaired = brood(local), brood(repaired)
    repaired = repaired._replace(cost=jnp.where(feasible(local.violation) | absent, jnp.inf,
                                                repaired.cost))
    local = local._replace(cost=jnp.where(absent, jnp.inf, local.cost))
    return jax.tree.map(lambda a, b: jnp.concatenate([a, b]), local, repaired)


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
    return -(-search.kept() // search.children)


def init(key: jax.Array, inst: Instance, ga: GAParams, config: Config,
         initial: jax.Array | None = None) -> MemeticState:
    """Generation 0, not yet educated: :func:`starting_tours` (``search.seeded()`` of them
    NNC-built), the warm-start tours ``initial`` (M, n) int32, if any, in the last M places;
    every cost infinite until :func:`advance` educates them (``done`` from ``-births``)."""
    search = config.search
    k_nnc, k_random, k_next = jax.random.split(key, 3)
    size = search.kept()
    tours = starting_tours(k_nnc, k_random, inst, ga, config.policy, size, search.seeded())
    if initial is not None and initial.shape[0]:
        tours = tours.at[size - initial.shape[0]:].set(initial)
    slots = search.slots(inst.n, config.max_route_points)
    return MemeticState(population=tours,
                        routes=jnp.zeros((size, config.max_routes + 1, slots), jnp.int32),
                        cost=jnp.full(size, jnp.inf, jnp.float32),
                        objective=jnp.zeros(size, jnp.float32),
                        violation=jnp.zeros(size, jnp.float32),
                        penalty=initial_penalty(inst) if search.infeasible else inst.weight,
                        stalled=jnp.zeros((), jnp.int32), unimproved=jnp.zeros((), jnp.int32),
                        key=k_next)


def _standing(state: MemeticState, search: SearchConfig) -> jax.Array:
    """(N,) what parents are chosen by (lower is better): the penalised cost, or with an
    infeasible subpopulation each individual's rank among its kind as a share of the kind
    (feasible ones by cost, infeasible ones by relaxed cost), so that both kinds breed."""
    if not search.infeasible:
        return state.cost
    ok = feasible(state.violation)
    loose = state.objective + state.penalty * state.violation
    return jnp.where(ok, _share_rank(ok, state.cost), _share_rank(~ok, loose))


def _share_rank(member: jax.Array, by: jax.Array) -> jax.Array:
    """(N,) each ``member``'s rank by ``by`` among the members, as a share of their number."""
    return rank(jnp.where(member, by, jnp.inf)) * (1.0 / jnp.maximum(member.sum(), 1))


def _children(state: MemeticState, inst: Instance, ga: GAParams, config: Config):
    """A generation's tours to educate (C, n): OX children of tournament parents, or fresh
    :func:`starting_tours` on a restart; whether it is one, and the next key."""
    search = config.search
    key, k_select, k_cross, k_nnc, k_random = jax.random.split(state.key, 5)
    parents = tournament(k_select, _standing(state, search), 2 * search.children,
                         2).reshape(-1, 2)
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


def _select(state: MemeticState, brood: Brood, restart, key, inst: Instance,
            config: Config) -> MemeticState:
    """The survivors of the population and its educated children, and the next penalty."""
    search = config.search
    merged = jax.tree.map(lambda a, b: jnp.concatenate([a, b]),
                          (state.population, state.routes, state.cost, state.objective,
                           state.violation), tuple(brood))
    succ = jax.vmap(lambda r: successors(r, inst.n))(merged[1])
    ranked = candidate_cost(state.cost, brood.cost, restart)
    penalty = state.penalty
    if search.infeasible:
        keep = grouped_survivors(ranked, merged[3] + penalty * merged[4], feasible(merged[4]),
                                 succ, (search.population, search.infeasible))
        share = feasible(brood.violation[:search.children]).mean()
        penalty = updated_penalty(penalty, share, inst)
    else:
        keep = survivors(ranked, succ, search.population)
    improved = brood.cost.min() < state.cost.min()
    population, routes, cost, objective, violations = (x[keep] for x in merged)
    return MemeticState(population=population, routes=routes, cost=cost, objective=objective,
                        violation=violations, penalty=penalty,
                        stalled=jnp.where(improved | restart, 0, state.stalled + 1),
                        unimproved=jnp.where(improved, 0, state.unimproved + 1), key=key)


def _own(brood: Brood, search: SearchConfig) -> Brood:
    """A brood without the child by route removal (:func:`jaxga.search.pool.removal_start`),
    where there is one: the last of each part (the local optima, and with an infeasible
    subpopulation the repairs)."""
    if not search.pool_steps:
        return brood
    c = search.children
    keep = jnp.arange(c) if not search.infeasible else jnp.concatenate(
        [jnp.arange(c), jnp.arange(c + 1, 2 * c + 1)])
    return jax.tree.map(lambda x: x[keep], brood)


def _born(brood: Brood, search: SearchConfig) -> Brood:
    """The B individuals of generation 0 from a brood: each child's local optimum, or with an
    infeasible subpopulation its repair where that is feasible."""
    if not search.infeasible:
        return brood
    local, repaired = (jax.tree.map(lambda x: x[k * search.children:(k + 1) * search.children],
                                    brood) for k in (0, 1))
    use = jnp.isfinite(repaired.cost) & feasible(repaired.violation)
    return jax.tree.map(lambda a, b: jnp.where(use.reshape((-1,) + (1,) * (a.ndim - 1)), b, a),
                        local, repaired)


def step(state: MemeticState, inst: Instance, ga: GAParams, config: Config,
         block: jax.Array) -> MemeticState:
    """One generation (``block`` -1), or the education of generation 0's tours
    ``block * children`` on (:func:`births`); ``block`` is () int32, not batched.

    A run whose best has not improved for ``search.restart`` generations restarts instead:
    its children are fresh :func:`starting_tours`, and only they and the best solution may
    survive (HGS's restart; under ``vmap`` both kinds of children cost the same, so the
    fresh ones replace the OX children rather than add to them). With ``search.pool_steps``,
    a generation educates one child more, by route removal
    (:func:`jaxga.search.pool.removal_start`; in generation 0 or on a restart an idle one,
    absent). Both kinds of step share one trace of the education, which is most of the
    program."""
    search = config.search
    birth = block >= 0
    places = block * search.children + jnp.arange(search.children)

    def unborn(state):
        return (state.population[places % search.kept()], jnp.zeros((), bool), state.key)

    tours, restart, key = jax.lax.cond(
        birth, unborn, lambda s: _children(s, inst, ga, config), state)
    if not search.pool_steps:
        brood = educate(tours, inst, config, search, state.penalty)
    else:  # one child more in a generation (in generation 0, an idle one, left out)
        def removal(s):  # a stream of its own: the generation's other draws stay as they are
            # On a restart only the fresh children and the best survive: no child of a member
            # and no step of the pool for one (saved where every run of a batch restarts).
            start, active = removal_start(s.routes, s.cost, jax.random.fold_in(s.key, 1), inst,
                                          config.policy, search.pool_steps, ~restart)
            return start, to_tour(start, inst.n)[0], active

        start, tour, pooled = jax.lax.cond(
            birth, lambda s: (s.routes[0], s.population[0], jnp.zeros((), bool)), removal, state)
        given = jnp.zeros(search.children + 1, bool).at[-1].set(pooled)
        brood = educate(jnp.concatenate([tours, tour[None]]), inst, config, search,
                        state.penalty, (jnp.broadcast_to(start, (search.children + 1,)
                                                         + start.shape), given))

    def place(state):
        born = _born(_own(brood, search), search)
        put = lambda a, b: a.at[places].set(b, mode="drop")  # noqa: E731
        return state.replace(population=put(state.population, born.tours),
                             routes=put(state.routes, born.routes),
                             cost=put(state.cost, born.cost),
                             objective=put(state.objective, born.objective),
                             violation=put(state.violation, born.violation))

    return jax.lax.cond(birth, place, lambda s: _select(s, brood, restart, key, inst, config),
                        state)


def best_so_far(state: MemeticState, inst: Instance, config: Config):
    """(tour (n,), route starts (n,), penalised cost ()) of the population's best solution;
    the starts mark its own routes, so no split is needed."""
    del config
    winner = jnp.argmin(state.cost)
    tour, starts = to_tour(state.routes[winner], inst.n)
    return tour, starts, state.cost[winner]


def advance(state: MemeticState, done: jax.Array, end: jax.Array, inst: Instance,
            ga: GAParams, config: Config, length: int) -> tuple[MemeticState, Chunk]:
    """Up to ``length`` more generations, stopping at ``end`` generations in all or once
    the run holds its target or has run out of patience (:func:`~jaxga.ga.instance.finished`;
    for a run advanced alone, unbatched, a real branch that frees the machine for the other
    runs); with ``done`` < 0 (from ``-births(config)``), the education of generation 0
    instead, block by block, and nothing after it.

    Args:
        done: () int32 generations already run (not batched, so that under ``vmap`` the stop
            stays a real branch).
        end: () int32 the run's generations in all (``config.generations``, traced: runs of
            other lengths share the program).
        length: generations per chunk (static).
    """
    first = births(config)

    def generation(state, index):
        g = done + index
        active = jnp.where(done < 0, g < 0, g < end)

        def run(s):  # the run's own branch inside: batched, under vmap it runs both sides
            held = (g >= 0) & finished(s.cost, s.unimproved, inst)
            return jax.lax.cond(held, lambda s: s, lambda s: step(
                s, inst, ga, config, jnp.where(g < 0, g + first, -1)), s)

        state = jax.lax.cond(active, run, lambda s: s, state)
        return state, (state.cost.min(), state.cost.mean())

    state, (best, mean) = jax.lax.scan(generation, state, jnp.arange(length))
    return state, Chunk(best, mean, *best_so_far(state, inst, config))
