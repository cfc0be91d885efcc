"""Education: best-improvement granular local search of one solution (Vidal et al. 2012).

Each iteration prices every move of the neighbourhood (:mod:`jaxga.search.moves`) and
applies the best one when it lowers the penalised cost by more than a relative
:data:`EPSILON`; the search stops at a local optimum or after ``max_moves`` moves
(``lax.while_loop``).

Under ``no_wait`` and ``flexible`` a route's schedule costs 5 to 20 times a ``wait`` one
(the candidate shifts, and the flexible dynamic program's prefix minima), so with
``screen`` set the neighbourhood is first priced under ``wait`` and only the ``screen``
moves of largest gain there are re-timed under the run's policy; the best of those is
applied when it improves. The search is then local-optimal only among the screened moves,
but every applied move and the reported cost are exact under the run's policy. The cost of each route is kept exact (re-timed whenever it changes), so
the reported cost is the oracle's cost of the returned routes.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance
from .moves import context, neighbourhood, price
from .routes import lengths
from .timing import route_costs, total_cost

# A move must gain this share of the cost: float32 costs of a few hundred yuan carry
# rounding near 1e-5 yuan per route, which must not pass for an improvement.
EPSILON = 1e-6


class Educated(NamedTuple):
    """A solution after local search."""

    routes: jax.Array  # (R, L) int32
    cost: jax.Array    # () float32 penalised cost, yuan
    moves: jax.Array   # () int32 moves applied


def local_search(routes: jax.Array, inst: Instance, near: jax.Array, policy: str,
                 max_routes: int, max_moves: int, screen: int | None = None) -> Educated:
    """Improve ``routes`` (R, L) by best-improvement moves until none improves.

    Args:
        routes: (R, L) int32 a solution of all n points (R >= max_routes + 1 leaves a spare).
        inst: the run's instance.
        near: (n, k) int32 granular neighbours.
        policy: timing policy (static).
        max_routes: the most non-empty routes allowed (static).
        max_moves: the most moves applied (static).
        screen: moves re-timed under ``policy`` after a ``wait`` pricing of all (static;
            None or ``wait``: every move is priced under ``policy`` directly).
    """
    n = inst.n

    screened = screen is not None and policy != "wait"

    def improve(carry):
        routes, costs, applied, _ = carry
        moves = neighbourhood(context(routes, n), near)
        if screened:
            rough = price(routes, route_costs(routes, inst, "wait"), moves, inst, "wait",
                          max_routes)
            _, chosen = jax.lax.top_k(rough.gain, min(screen, rough.gain.shape[0]))
            moves = jax.tree.map(lambda x: x[chosen], moves)
        priced = price(routes, costs, moves, inst, policy, max_routes)
        best = jnp.argmax(priced.gain)
        total = total_cost(costs, (lengths(routes) > 0).sum(), inst)
        better = priced.gain[best] > EPSILON * jnp.maximum(jnp.abs(total), 1.0)
        ra, rb = priced.rows[best, 0], priced.rows[best, 1]
        # Inside one route both rows are the same and carry the same new route.
        new_routes = routes.at[ra].set(priced.routes[best, 0]).at[rb].set(priced.routes[best, 1])
        new_costs = costs.at[ra].set(priced.costs[best, 0]).at[rb].set(priced.costs[best, 1])
        return (jnp.where(better, new_routes, routes), jnp.where(better, new_costs, costs),
                applied + better, better)

    def going(carry):
        return carry[3] & (carry[2] < max_moves)

    costs = route_costs(routes, inst, policy)
    start = (routes, costs, jnp.zeros((), jnp.int32), jnp.ones((), bool))
    routes, costs, moves, _ = jax.lax.while_loop(going, improve, start)
    return Educated(routes, total_cost(costs, (lengths(routes) > 0).sum(), inst), moves)
