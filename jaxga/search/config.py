"""Static options of the memetic engine (:mod:`jaxga.search.engine`)."""

from __future__ import annotations

import dataclasses

from ..errors import JaxgaError

# Route removal by the ejection pool by default from this many points on, where a route
# holds at most POOL_ROUTE_POINTS (the padded route length L), with this many steps: it
# found a UAV fewer at 100 and 200 points and bought nothing at 20 or 50; a step costs
# O(L), and on routes of 72 slots (Solomon's R2 and RC2) it took the time of most
# generations (docs/algorithm.md, "Route removal by an ejection pool").
POOL_POINTS = 100
POOL_ROUTE_POINTS = 32
POOL_STEPS = 300


@dataclasses.dataclass(frozen=True)
class SearchConfig:
    """Static choices of the memetic search: each fixes a shape or a loop bound, so each value
    compiles its own program. Hashable by value.

    Attributes:
        population: educated individuals kept per run (HGS's mu, smaller: each is a local
            optimum, so few are needed).
        children: children made and educated each generation (HGS makes one at a time; a
            batch keeps the vector units busy).
        neighbours: granular neighbours per point (HGS's Gamma): the moves relate a point only
            to its nearest ones in space and time (:mod:`jaxga.search.neighbours`).
        max_moves: moves one local search applies at most (an education runs up to three).
        eject_moves: moves applied at most by the search after an ejection (None, or more
            than ``max_moves``: ``max_moves``): that search mostly repairs the windows and
            batteries the ejection broke, and where no plan of the smaller fleet is near, it
            runs to its cap, the dearest part of a generation on large instances.
        rounds: moves a local search iteration applies at most, each on routes the others
            leave alone (each iteration prices the whole neighbourhood, so a solution of
            many routes reaches its local optimum in fewer of them).
        route_points: points a route may hold (L, the padded route length); None: the run's
            ``Config.max_route_points``, else n.
        lanes: solutions a local search moves at a time; a child that reaches its local
            optimum gives its lane to the next (:func:`jaxga.search.local_search.local_search`),
            so a generation pays about its children's average search rather than the
            longest (None: every child at once). The results do not depend on it.
        nnc_share: share of the initial population built by NNC when the run's GA parameters
            ask for NNC seeding.
        screen: moves of each of the 13 kinds of move priced exactly per local search
            iteration, those of largest constant-time estimated gain (None: every move;
            see :mod:`jaxga.search.local_search`).
        wide: how deep into each kind's ranking by estimate the search looks, ``screen``
            moves per iteration, before it stops at a local optimum, under ``wait`` (None:
            only the ``screen`` best; rounded up to a multiple of ``screen``; measured on
            factory20-open, a wide pass of every move found nothing the GA did not, at 6
            times the cost).
        wide_flexible: ``wide`` under ``no_wait`` and ``flexible``, whose estimates rank
            moves poorly (they start a point with a new predecessor where the route's
            schedule, built for its old predecessor, puts it): on factory20-open under
            ``flexible`` the screened search alone stops at a 208.61 plan in most seeds, and
            looking 32 deep is what leaves it.
        eject: after the local search, empty the solution's smallest route by cheapest
            insertion of its points, search again and keep the better local optimum
            (:mod:`jaxga.search.eject`), so that a UAV fewer is reachable where every move
            towards it alone raises the cost.
        pool_steps: each generation, one child more: a feasible member of the population
            with the fewest routes, a random route of it removed by an ejection pool of at
            most this many steps (:mod:`jaxga.search.pool`; each step places one point, or
            exchanges it for one or two others), then educated within the fleet left; 0:
            none; None (the default): :data:`POOL_STEPS` for a problem of at least
            :data:`POOL_POINTS` points whose routes hold at most :data:`POOL_ROUTE_POINTS`,
            else none (:meth:`for_problem`; the engine alone reads None as none). By
            measurement: it finds plans of a UAV fewer that the search alone misses where
            windows are tight, at a price in every generation, which on small problems, or
            on long routes, buys nothing (docs/algorithm.md).
        restart: generations without a better best after which a run's population restarts
            from fresh tours and its best solution (HGS's restart: a population of local
            optima that stalls has converged; None: never). Below the default patience of
            ``solve`` (a run stops after 10 generations without a better plan), so that a
            run stuck in a poor basin restarts before it stops.
        infeasible: infeasible individuals kept per run beside the ``population`` feasible
            ones (HGS's infeasible subpopulation; 0: none). With it, the education searches
            under a penalty of infeasibility that adapts per run, so that a child may cross
            plans that break a window or a battery (a UAV fewer often lies behind them), and
            repairs an infeasible result under the full penalty (:mod:`jaxga.search.penalty`).
    """

    population: int = 16
    children: int = 16
    neighbours: int = 10
    max_moves: int = 100
    rounds: int = 8
    eject_moves: int | None = 25
    route_points: int | None = None
    lanes: int | None = 2
    nnc_share: float = 0.25
    screen: int | None = 8
    wide: int | None = None
    wide_flexible: int | None = 32
    eject: bool = True
    pool_steps: int | None = None
    restart: int | None = 5
    infeasible: int = 0

    def __post_init__(self):
        def whole(x, least):
            return isinstance(x, int) and not isinstance(x, bool) and x >= least

        checks = [
            ("population", self.population, whole(self.population, 2), "a whole number >= 2"),
            ("children", self.children, whole(self.children, 1), "a whole number >= 1"),
            ("neighbours", self.neighbours, whole(self.neighbours, 1), "a whole number >= 1"),
            ("max_moves", self.max_moves, whole(self.max_moves, 0), "a whole number >= 0"),
            ("rounds", self.rounds, whole(self.rounds, 1), "a whole number >= 1"),
            ("eject_moves", self.eject_moves,
             self.eject_moves is None or whole(self.eject_moves, 0),
             "None or a whole number >= 0"),
            ("route_points", self.route_points,
             self.route_points is None or whole(self.route_points, 1),
             "None or a whole number >= 1"),
            ("lanes", self.lanes, self.lanes is None or whole(self.lanes, 1),
             "None or a whole number >= 1"),
            ("nnc_share", self.nnc_share, isinstance(self.nnc_share, (int, float))
             and 0 <= self.nnc_share <= 1, "in [0, 1]"),
            ("screen", self.screen, self.screen is None or whole(self.screen, 1),
             "None or a whole number >= 1"),
            ("wide", self.wide, self.wide is None or whole(self.wide, 1),
             "None or a whole number >= 1"),
            ("wide_flexible", self.wide_flexible,
             self.wide_flexible is None or whole(self.wide_flexible, 1),
             "None or a whole number >= 1"),
            ("eject", self.eject, isinstance(self.eject, bool), "True or False"),
            ("pool_steps", self.pool_steps,
             self.pool_steps is None or whole(self.pool_steps, 0),
             "None or a whole number >= 0"),
            ("restart", self.restart, self.restart is None or whole(self.restart, 1),
             "None or a whole number >= 1"),
            ("infeasible", self.infeasible, whole(self.infeasible, 0), "a whole number >= 0"),
        ]
        for name, value, ok, what in checks:
            if not ok:
                raise JaxgaError(f"{name}: must be {what} (got {value!r})")

    def for_problem(self, n: int, slots: int) -> SearchConfig:
        """These options for a problem of ``n`` points and routes of ``slots`` (L, as
        :meth:`slots` gives it): a ``pool_steps`` of None resolved (see the class)."""
        if self.pool_steps is not None:
            return self
        pooled = n >= POOL_POINTS and slots <= POOL_ROUTE_POINTS
        return dataclasses.replace(self, pool_steps=POOL_STEPS if pooled else 0)

    def kept(self) -> int:
        """Individuals a run keeps between generations: the feasible and infeasible ones."""
        return self.population + self.infeasible

    def eject_cap(self) -> int:
        """Moves the search after an ejection applies at most."""
        return self.max_moves if self.eject_moves is None else min(self.eject_moves,
                                                                   self.max_moves)

    def wide_for(self, policy: str) -> int | None:
        """How deep into each kind's ranking the local search looks under ``policy``."""
        return self.wide if policy == "wait" else self.wide_flexible

    def slots(self, n: int, max_route_points: int | None) -> int:
        """L, the padded length of a route for ``n`` points."""
        bound = self.route_points or max_route_points or n
        return min(bound, n)

    def seeded(self) -> int:
        """Individuals of the initial population built by NNC in NNC-seeded runs."""
        if self.nnc_share == 0:
            return 0
        return max(1, int(round(self.nnc_share * self.population)))
