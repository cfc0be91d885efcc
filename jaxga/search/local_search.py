"""Education: best-improvement granular local search of solutions (Vidal et al. 2012).

An iteration looks at every move of every point with its granular neighbours
(:mod:`jaxga.search.moves`), prices them, and applies the best one when it lowers the
penalised cost by more than a relative :data:`EPSILON`, then, up to ``rounds`` moves in
all, the best moves on routes no earlier one changed while each still lowers the cost; the
search stops at a local optimum or after ``max_moves`` moves. A batch of solutions is
searched a few at a time, in lanes that each take the next solution once theirs has stopped
(one ``lax.while_loop``; :func:`local_search`).

Pricing a move exactly re-times its two routes (O(L)); with ``screen`` set, each kind of move
(a variant of a family: relocate of 1, 2 or 3 points, after or before; swap of 1 or 2
points with 1 or 2) is first ranked by the constant-time estimate of
:mod:`jaxga.search.screen` and only its ``screen`` best moves are priced exactly (HGS
prices every move in constant time; here the exact price is the policy's full schedule, so
the estimate only chooses what to price). With ``wide`` set too, an iteration that finds
no improving move goes deeper into each ranking, ``screen`` moves per iteration down to rank
``wide``, keeping the best move seen and applying it at the end of that sweep if it
improves, before the search stops; after a move the search prices the top of the
rankings again. The search is then local-optimal among the ``wide`` best-ranked moves of
each kind, every iteration prices the same number of moves (one trace, and under ``vmap``
no child pays more than a screened iteration for another's deeper look), every applied
move is priced exactly, and the cost of each route is kept exact, so the reported cost is
the oracle's cost of the returned routes.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance
from ..ga.loops import varying
from . import moves, screen as estimates
from .routes import lengths
from .timing import route_costs, total_cost

# A move must gain this share of the cost: float32 costs of a few hundred yuan carry
# rounding near 1e-5 yuan per route, which must not pass for an improvement.
EPSILON = 1e-6


class Family(NamedTuple):
    """A move family: its exact proposal and its estimate, each called as
    ``f(u, v, context, *variant)``, and its variants: the values of their extra arguments,
    traced, so that one trace serves them all, and whether ``v`` may be the depot (the first
    empty route) in each."""

    propose: object
    estimate: object
    variants: tuple[tuple, ...]
    to_depot: tuple[bool, ...]


# relocate's (span, before): after a neighbour or the depot (a new route), or before one
_RELOCATE = tuple((s, b) for s in (1, 2, 3) for b in (False, True))
# swap's (span_u, span_v), those of HGS-CVRP
_SWAP = ((1, 1), (2, 1), (2, 2))
FAMILIES = (
    Family(moves.relocate, estimates.relocate, _RELOCATE, tuple(not b for _, b in _RELOCATE)),
    Family(moves.swap, estimates.swap, _SWAP, (False,) * len(_SWAP)),
    Family(moves.two_opt, estimates.two_opt, ((),), (False,)),
    Family(moves.two_opt_star, estimates.two_opt_star, ((False,), (True,)), (True, False)),
    Family(moves.two_opt_star_swap, estimates.two_opt_star_swap, ((),), (False,)),
)


class Educated(NamedTuple):
    """A solution after local search."""

    routes: jax.Array  # (R, L) int32
    cost: jax.Array    # () float32 penalised cost, yuan
    moves: jax.Array   # () int32 moves applied


def _pairs(near: jax.Array, to_depot: bool, padded: bool):
    """(u, v) node pairs (P,) of a variant: every point with each neighbour, then with the
    depot (``to_depot``) or, when ``padded``, the same number of pairs (u, 0) after all the
    others, which no such variant accepts (so that the variants of a family share P)."""
    n, k = near.shape
    u = jnp.arange(1, n + 1, dtype=jnp.int32)
    if to_depot:
        targets = jnp.concatenate([near, jnp.zeros((n, 1), near.dtype)], axis=1)
        return jnp.repeat(u, k + 1), targets.ravel()
    pairs = jnp.repeat(u, k), near.ravel()
    if padded:
        pairs = jnp.concatenate([pairs[0], u]), jnp.concatenate([pairs[1], jnp.zeros_like(u)])
    return pairs


def candidates(routes: jax.Array, inst: Instance, near: jax.Array, policy: str,
               max_routes: int | jax.Array, screen: int | None, depth: int = 1,
               rank: jax.Array | int = 0) -> moves.Proposal:
    """The moves to price exactly: all of them (``screen`` None), or of each variant's moves
    ranked by estimated gain, the ``screen`` from place ``rank * screen`` on, among the first
    ``depth * screen`` (``rank`` may be traced, below ``depth``; where a variant has fewer
    moves, the last ``screen`` of them, so deep ranks repeat moves); stacked family by
    family, variant by variant, shape (M,); with several centres or UAV types, then every
    exchange of two rows' routes (:func:`jaxga.search.moves.exchanges`)."""
    ctx = moves.context(routes, inst.n)
    if screen is not None:
        est = estimates.Estimator(routes, ctx, estimates.schedule(routes, ctx, inst, policy), inst,
                                  max_routes)
    parts = []
    for family in FAMILIES:
        padded = any(family.to_depot)
        pairs = [_pairs(near, d, padded) for d in family.to_depot]
        u, v = jnp.stack([p[0] for p in pairs]), jnp.stack([p[1] for p in pairs])
        args = tuple(jnp.asarray(values) for values in zip(*family.variants))

        def variant(us, vs, *extra, family=family):
            if screen is not None:
                rough = jax.vmap(lambda a, b: family.estimate(a, b, est, *extra))(us, vs)
                # XLA's CPU top-k ranks ties (invalid moves, equal estimates) by index, as a
                # stable sort would, row by row: a run's moves do not depend on its batch. It
                # is 15 times faster than a sort here.
                ranked = jax.lax.top_k(rough, min(depth * screen, rough.shape[0]))[1]
                chosen = jax.lax.dynamic_slice(ranked, (rank * screen,),
                                               (min(screen, ranked.shape[0]),))
                us, vs = us[chosen], vs[chosen]
            return jax.vmap(lambda a, b: family.propose(a, b, ctx, *extra))(us, vs)

        proposal = jax.vmap(variant)(u, v, *args)
        parts.append(jax.tree.map(lambda x: x.reshape(-1, *x.shape[2:]), proposal))
    if inst.vehicles is not None:  # a route may change its UAV: every pair, priced exactly
        parts.append(moves.exchanges(ctx))
    return jax.tree.map(lambda *xs: jnp.concatenate(xs), *parts)


def _apply(routes, costs, rows, new_routes, new_costs):
    """The solution (R, L) and its route costs (R,) with rows ``rows`` (2,) replaced by
    ``new_routes`` (2, L) costing ``new_costs`` (2,)."""
    # Inside one route both rows are the same and carry the same new route.
    return (routes.at[rows[0]].set(new_routes[0]).at[rows[1]].set(new_routes[1]),
            costs.at[rows[0]].set(new_costs[0]).at[rows[1]].set(new_costs[1]))


class _Move(NamedTuple):
    """One priced move (:class:`~jaxga.search.moves.Priced`, one entry)."""

    gain: jax.Array    # () yuan
    rows: jax.Array    # (2,) int32
    routes: jax.Array  # (2, L) int32
    costs: jax.Array   # (2,) float32


def _no_move(slots: int) -> _Move:
    return _Move(jnp.full((), -jnp.inf, jnp.float32), jnp.zeros(2, jnp.int32),
                 jnp.zeros((2, slots), jnp.int32), jnp.zeros(2, jnp.float32))


def _disjoint(routes, costs, priced: moves.Priced, inst: Instance, rounds: int, slack,
              max_routes, budget):
    """Apply up to ``rounds`` improving moves of ``priced`` (static), each on routes no
    earlier one changed: round by round the best such move, the first when it gains more
    than ``slack``, each later one while the solution's cost still falls by more than
    ``slack`` with it (route costs add exactly, the fleet penalty need not) within
    ``max_routes`` routes, and no more than ``budget`` moves in all. Returns the routes,
    their costs and the number of moves applied."""

    def one(carry, first):
        routes, costs, touched, count, going = carry
        gain = jnp.where(touched[priced.rows].any(axis=1), -jnp.inf, priced.gain)
        m = jnp.argmax(gain)
        new_routes, new_costs = _apply(routes, costs, priced.rows[m], priced.routes[m],
                                       priced.costs[m])
        ok = going & (gain[m] > slack) & (count < budget) & (first | (
            (total_cost(new_costs, new_routes, inst)
             < total_cost(costs, routes, inst) - slack)
            & ((lengths(new_routes) > 0).sum() <= max_routes)))
        keep = lambda a, b: jnp.where(ok, a, b)  # noqa: E731
        return (keep(new_routes, routes), keep(new_costs, costs),
                touched.at[priced.rows[m]].set(ok | touched[priced.rows[m]]),
                count + ok, ok), None

    carry = (routes, costs, jnp.zeros(routes.shape[0], bool), jnp.zeros((), jnp.int32),
             jnp.ones((), bool))
    routes, costs, _, count, _ = jax.lax.scan(one, carry, jnp.arange(rounds) == 0)[0]
    return routes, costs, count


def _step(carry, inst: Instance, near, policy: str, max_routes: int | jax.Array,
          max_moves: int | jax.Array, screen: int | None, depth: int, rounds: int):
    """One iteration, pricing the candidate moves of the carry's rank.

    At rank 0 (the ``screen`` best of each kind): apply the best move when it improves, and
    then, up to ``rounds`` moves in all, the best moves on other routes while the solution
    still improves with them (:func:`_disjoint`; each route keeps its exact cost, as they
    change different rows; they save iterations, as every iteration prices the whole
    neighbourhood, and under ``vmap`` every child waits for the one that needs the most);
    with no improving move, go on to rank 1. At deeper ranks the best move seen is kept,
    and the last rank applies it if it improves: the sweep of ranks 1 to ``depth - 1`` is
    one best-improvement iteration over the ``depth * screen`` best of each kind, priced
    ``screen`` at a time. After a move, the next iteration is at rank 0 again."""
    routes, costs, applied, rank, pending = carry
    priced = moves.price(routes, costs, candidates(routes, inst, near, policy, max_routes,
                                                   screen, depth, rank),
                         inst, policy, max_routes)
    slack = EPSILON * jnp.maximum(jnp.abs(total_cost(costs, routes, inst)), 1.0)
    many_routes, many_costs, many = _disjoint(routes, costs, priced, inst, rounds, slack,
                                              max_routes, max_moves - applied)
    best = jnp.argmax(priced.gain)
    top = rank == 0
    move = _Move(priced.gain[best], priced.rows[best], priced.routes[best], priced.costs[best])
    seen = jax.tree.map(lambda a, b: jnp.where(priced.gain[best] > pending.gain, a, b),
                        move, pending)
    commit = ~top & (rank == depth - 1) & (seen.gain > slack)
    swept_routes, swept_costs = _apply(routes, costs, *seen[1:])
    pick = lambda a, b, c: jnp.where(top, a, jnp.where(commit, b, c))  # noqa: E731
    moved = jnp.where(top, many > 0, commit)
    return _Carry(pick(many_routes, swept_routes, routes), pick(many_costs, swept_costs, costs),
                  applied + jnp.where(top, many, commit),
                  jnp.where(moved, 0, rank + 1),
                  jax.tree.map(lambda a, b: jnp.where(top | moved, a, b),
                               _no_move(routes.shape[1]), seen))


def local_search(routes: jax.Array, inst: Instance, near: jax.Array, policy: str,
                 max_routes: int | jax.Array, max_moves: int | jax.Array,
                 screen: int | None = None,
                 wide: int | None = None, active: bool | jax.Array = True,
                 rounds: int = 2, lanes: int | None = None) -> Educated:
    """Improve each solution of ``routes`` (C, R, L) by best-improvement moves until none
    improves, ``lanes`` of them at a time.

    With ``screen`` set, each iteration prices ``screen`` moves per kind, chosen by estimate;
    with ``wide`` set too, the search stops only once the ``wide`` best-ranked moves of each
    kind, ``screen`` per iteration, hold no improving move (see the module's docstring).

    The solutions queue for the lanes: every iteration moves each lane's solution by one
    :func:`_step`, and a lane whose solution has stopped takes the next one. Searches of a
    batch need very different numbers of iterations (from children of one generation: 2 on
    average, up to 10), and a batch searched at once, as ``vmap`` runs it, pays its slowest
    one on every solution; the lanes pay about the average. Each solution goes through the
    same iterations in any lane, so the result does not depend on ``lanes``.

    Args:
        routes: (C, R, L) int32 solutions of all n points (R >= max_routes + 1 leaves a
            spare).
        inst: the run's instance.
        near: (n, k) int32 granular neighbours.
        policy: timing policy (static).
        max_routes: the most non-empty routes allowed (a number, or traced () or (C,) int32).
        max_moves: the most moves applied (a number, or traced () or (C,) int32).
        screen: moves of each kind priced exactly per iteration, chosen by estimate
            (static; None: every move, and ``wide`` is ignored).
        wide: moves of each kind, by estimate, among which the search is local-optimal
            when it stops (static; rounded up to a multiple of ``screen``; None: ``screen``).
        active: False: no search, the routes as given (may be traced, () or (C,)).
        rounds: the most moves, on different routes, an iteration applies (static, >= 1).
        lanes: solutions searched at a time (static; None or more than C: C).

    Returns:
        :class:`Educated` with a leading axis C.
    """
    count, _, slots = routes.shape
    width = count if lanes is None else max(1, min(lanes, count))
    depth = 1 if screen is None or wide is None else max(1, -(-wide // screen))
    per = lambda x: jnp.broadcast_to(jnp.asarray(x, jnp.int32), (count,))  # noqa: E731
    max_routes, max_moves = per(max_routes), per(max_moves)
    searched = jnp.broadcast_to(jnp.asarray(active), (count,)) & (max_moves > 0)
    costs = jax.vmap(lambda r: route_costs(r, inst, policy))(routes)
    # The queue: the solutions to search, in order; the others keep their routes.
    queue = jnp.argsort(~searched, stable=True).astype(jnp.int32)
    waiting = searched.sum(dtype=jnp.int32)
    unmoved = varying((jnp.zeros((), jnp.int32), _no_move(slots)), routes)

    def fresh(child):
        """The carries (W,) of a search starting at the solutions ``child`` (W,)."""
        none = jax.tree.map(lambda x: jnp.broadcast_to(x, child.shape + x.shape), unmoved)
        return _Carry(routes[child], costs[child], none[0], none[0], none[1])

    def step(carry, child):
        return _step(carry, inst, near, policy, max_routes[child], max_moves[child], screen,
                     depth, rounds)

    def body(loop: _Queue) -> _Queue:
        child = jnp.maximum(loop.child, 0)
        busy = loop.child >= 0
        moved = jax.vmap(step)(loop.lanes, child)
        lanes = jax.tree.map(lambda a, b: jnp.where(_rows(busy, a), a, b), moved, loop.lanes)
        done = busy & ((lanes.rank >= depth) | (lanes.applied >= max_moves[child]))
        put = jnp.where(done, child, count)  # count: out of range, dropped
        found = jax.tree.map(lambda out, new: out.at[put].set(new, mode="drop"), loop.found,
                             (lanes.routes, lanes.costs, lanes.applied))
        place = loop.taken + jnp.cumsum(done) - 1
        refill = done & (place < waiting)
        following = queue[jnp.clip(place, 0, count - 1)]
        lanes = jax.tree.map(lambda a, b: jnp.where(_rows(refill, a), a, b), fresh(following),
                             lanes)
        return _Queue(lanes, jnp.where(refill, following, jnp.where(done, -1, loop.child)),
                      loop.taken + refill.sum(dtype=jnp.int32), found)

    first = queue[:width]
    loop = _Queue(fresh(first), *varying((jnp.where(jnp.arange(width) < waiting, first, -1),
                                          jnp.minimum(waiting, width)), routes),
                  (routes, costs, varying(jnp.zeros(count, jnp.int32), routes)))
    loop = jax.lax.while_loop(lambda q: (q.child >= 0).any(), body, loop)
    routes, costs, applied = loop.found
    return Educated(routes, jax.vmap(lambda c, r: total_cost(c, r, inst))(costs, routes),
                    applied)


def _rows(mask: jax.Array, like: jax.Array) -> jax.Array:
    """``mask`` (W,) shaped to broadcast against ``like`` (W, ...)."""
    return mask.reshape(mask.shape + (1,) * (like.ndim - 1))


class _Carry(NamedTuple):
    routes: jax.Array   # (R, L) int32
    costs: jax.Array    # (R,) float32 penalised cost of each route
    applied: jax.Array  # () int32 moves applied
    rank: jax.Array     # () int32 which screen of each kind's ranking the next iteration prices
    pending: _Move      # the best move of the sweep of deeper ranks so far


class _Queue(NamedTuple):
    lanes: _Carry       # (W, ...) the search in each lane
    child: jax.Array    # (W,) int32 the solution each lane searches; -1: none
    taken: jax.Array    # () int32 solutions of the queue given a lane so far
    found: tuple        # (C, R, L) routes, (C, R) their costs, (C,) moves applied
