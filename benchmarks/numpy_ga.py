"""The paper's hybrid GA written plainly in NumPy: the peer that ``peers.py`` times.

The same algorithm as jaxga's engine (docs/algorithm.md), policy ``wait`` and the optimal split only:
NNC initial solutions for a share of the population (the first one the plain rule, the others
with a random first point and the runner-up taken at a step with probability ``noise``),
tournament selection with replacement, Davis' order crossover (OX), one swap mutation per
mutated child, generation gap GGAP (the best survive), adaptive rates of formula (15), and
Prins' optimal split into at most T routes with jaxga's penalised cost (:mod:`jaxga.penalty`:
a weight per violation plus the weight times its size). Everything is float64; the
population is vectorised where NumPy makes that plain (the split, selection, mutation), and
the crossover loops over children.

:func:`split_tour` decodes one tour in plain Python (the fitness the DEAP peer calls);
:func:`split_costs` decodes a population at once; ``peers.py`` checks both against jaxga's
oracle.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxga.penalty import horizon, violation_weight

# Slack for comparing seconds and battery fractions, as jaxga's oracle (jaxga.evaluate).
EPS = 1e-9


@dataclasses.dataclass(frozen=True)
class Problem:
    """One run's data in float64. Per-node arrays have shape (n + 1,), node 0 the depot
    (a dummy entry 0 there).

    Attributes:
        distances: (n + 1, n + 1) metres. travel: (n + 1, n + 1) seconds of flight.
        window_start, window_end: agreed window s_i, e_i, seconds.
        tolerance_end: tolerance window end E_i, seconds (under ``wait`` no start precedes
            s_i >= S_i, so S_i never binds).
        service: inspection time A_i, seconds.
        fleet: T. speed: m/s. fixed: C_e, yuan. flight_per_m: C_d. hover_per_s: C_h.
        late_per_s: theta2 (theta1 never applies under ``wait``).
        cruise_limit, hover_limit: alpha, delta, seconds.
        weight: yuan per violation and per unit of its size; horizon: seconds that make one
            unit of a window violation's size.
    """

    distances: np.ndarray
    travel: np.ndarray
    window_start: np.ndarray
    window_end: np.ndarray
    tolerance_end: np.ndarray
    service: np.ndarray
    fleet: int
    speed: float
    fixed: float
    flight_per_m: float
    hover_per_s: float
    late_per_s: float
    cruise_limit: float
    hover_limit: float
    weight: float
    horizon: float

    @property
    def n(self) -> int:
        """Number of points."""
        return len(self.service) - 1


def make_problem(distances: np.ndarray, params) -> Problem:
    """The :class:`Problem` of distances (n + 1, n + 1) metres and a :class:`jaxga.Params`."""
    p = params.replace(**{k: np.asarray(v, dtype=np.float64) for k, v in params.items()})
    by_node = lambda x: np.concatenate([[0.0], x])  # noqa: E731
    distances = np.asarray(distances, dtype=np.float64)
    return Problem(
        distances=distances, travel=distances / float(p.speed),
        window_start=by_node(p.window_start), window_end=by_node(p.window_end),
        tolerance_end=by_node(p.tolerance_end), service=by_node(p.service),
        fleet=int(p.fleet), speed=float(p.speed), fixed=float(p.fixed),
        flight_per_m=float(p.flight_per_m), hover_per_s=float(p.hover_per_s),
        late_per_s=float(p.late_per_s), cruise_limit=float(p.cruise_limit),
        hover_limit=float(p.hover_limit), weight=float(violation_weight(np, distances, p)),
        horizon=float(horizon(np, p)),
    )


def closed_cost(pr: Problem, dist, home, service, wait, penalty, count, excess):
    """Penalised cost of a closed route, yuan (scalars or arrays alike).

    Args:
        dist: metres flown before the return leg; home: metres of the return leg.
        service: seconds of inspection; wait: seconds hovered waiting.
        penalty: window penalties, yuan; count: late starts beyond E_i; excess: their seconds
            beyond E_i.
    """
    flight = dist + home
    battery = flight / pr.speed / pr.cruise_limit + (service + wait) / pr.hover_limit
    over = battery > 1.0 + EPS
    cost = pr.fixed + pr.flight_per_m * flight + pr.hover_per_s * service + penalty
    return cost + pr.weight * (count + excess / pr.horizon + over * battery)


def route_table(tour, pr: Problem) -> np.ndarray:
    """(n, n) penalised cost of serving tour positions i..j as one route (inf where j < i),
    for a tour (n,) of points 0..n-1, in plain Python.

    The UAV takes off to reach its first point as that window opens and starts each
    inspection at ``max(arrival, s_i)`` (policy ``wait``).
    """
    nodes = [int(t) + 1 for t in tour]
    n = len(nodes)
    travel, dist = pr.travel.tolist(), pr.distances.tolist()
    s, e, E, A = (x.tolist() for x in (pr.window_start, pr.window_end, pr.tolerance_end,
                                       pr.service))
    table = np.full((n, n), np.inf)
    for i in range(n):
        clock = max(0.0, s[nodes[i]] - travel[0][nodes[i]])
        prev, metres, served, waited, penalty, count, excess = 0, 0.0, 0.0, 0.0, 0.0, 0, 0.0
        for j in range(i, n):
            node = nodes[j]
            arrival = clock + travel[prev][node]
            start = max(arrival, s[node])
            if start > E[node] + EPS:
                count += 1
                excess += start - E[node]
            penalty += pr.late_per_s * max(start - e[node], 0.0)
            metres += dist[prev][node]
            served += A[node]
            waited += start - arrival
            clock = start + A[node]
            prev = node
            table[i, j] = closed_cost(pr, metres, dist[node][0], served, waited, penalty,
                                      count, excess)
    return table


def split_tour(tour, pr: Problem) -> tuple[float, list[list[int]]]:
    """Prins' optimal split of one tour (n,) of points 0..n-1 into at most T routes.

    Returns:
        (penalised cost in yuan, the routes as lists of node indices 1..n).
    """
    table = route_table(tour, pr)
    n = len(tour)
    best = np.full(n + 1, np.inf)
    best[0] = 0.0
    layers, preds = [best], []
    for _ in range(pr.fleet):
        through = layers[-1][:n, None] + table
        layer = np.full(n + 1, np.inf)
        layer[1:] = through.min(axis=0)
        layers.append(layer)
        preds.append(np.concatenate([[0], through.argmin(axis=0)]))
    used = int(np.argmin([layer[n] for layer in layers[1:]])) + 1
    routes, end = [], n
    for k in range(used, 0, -1):
        begin = int(preds[k - 1][end])
        routes.append([int(t) + 1 for t in tour[begin:end]])
        end = begin
    return float(layers[used][n]), routes[::-1]


def split_costs(tours: np.ndarray, pr: Problem) -> np.ndarray:
    """Penalised costs (N,) of the optimal split of tours (N, n), vectorised over the tours
    and the route starts (the same arithmetic as :func:`split_tour`)."""
    count_tours, n = tours.shape
    nodes = tours + 1
    rows = np.arange(count_tours)
    first = np.arange(n)[None, :]
    state = {k: np.zeros((count_tours, n)) for k in
             ("clock", "metres", "served", "waited", "penalty", "count", "excess")}
    table = np.full((count_tours, n, n), np.inf)
    for j in range(n):
        node = nodes[:, j]
        for a in state.values():
            a[:, j] = 0.0
        prev = nodes[:, j - 1] if j else np.zeros(count_tours, int)
        s, e, E, A = (x[node][:, None] for x in (pr.window_start, pr.window_end,
                                                 pr.tolerance_end, pr.service))
        takeoff = pr.travel[0, node][:, None]
        opens = first == j
        arrival = np.where(opens, np.maximum(0.0, s - takeoff) + takeoff,
                           state["clock"] + pr.travel[prev, node][:, None])
        start = np.maximum(arrival, s)
        late = start > E + EPS
        state["count"] += late
        state["excess"] += np.where(late, start - E, 0.0)
        state["penalty"] += pr.late_per_s * np.maximum(start - e, 0.0)
        state["metres"] += np.where(opens, pr.distances[0, node][:, None],
                                    pr.distances[prev, node][:, None])
        state["served"] += A
        state["waited"] += start - arrival
        state["clock"] = start + A
        cost = closed_cost(pr, state["metres"], pr.distances[node, 0][:, None], state["served"],
                           state["waited"], state["penalty"], state["count"], state["excess"])
        table[:, :, j] = np.where(first <= j, cost, np.inf)
    best = np.full((count_tours, n + 1), np.inf)
    best[:, 0] = 0.0
    totals = []
    for _ in range(pr.fleet):
        layer = np.full((count_tours, n + 1), np.inf)
        layer[:, 1:] = (best[:, :n, None] + table).min(axis=1)
        best = layer
        totals.append(best[rows, n])
    return np.min(totals, axis=0)


def nnc_tour(rng: np.random.Generator, pr: Problem, weights=(0.6, 0.3, 0.1), noise: float = 0.2,
             randomised: bool = False) -> np.ndarray:
    """One NNC giant tour (n,) of points 0..n-1 (paper section 3.6).

    From the last point the UAV goes to the unvisited point j minimising
    ``d1 t_ij + d2 (s_j - tau) + d3 (e_j - (tau + t_ij))`` among those that keep its route
    feasible (tau: the end of its last inspection, 0 at the depot); when none does, a new UAV
    starts (from its feasible points, or any unvisited one). ``randomised`` draws the first
    point and takes the runner-up with probability ``noise``.
    """
    n, d1, d2, d3 = pr.n, *weights
    nodes = np.arange(1, n + 1)
    visited = np.zeros(n, bool)
    route = _empty_route()
    last, tour = 0, []
    for index in range(n):
        ok_here = _feasible_next(route, last, nodes, pr) & ~visited
        if not ok_here.any():
            route, last = _empty_route(), 0
            ok_fresh = _feasible_next(route, last, nodes, pr) & ~visited
            allowed = ok_fresh if ok_fresh.any() else ~visited
        else:
            allowed = ok_here
        leg = pr.travel[last, nodes]
        tau = route["clock"]
        score = d1 * leg + d2 * (pr.window_start[nodes] - tau) + d3 * (
            pr.window_end[nodes] - (tau + leg))
        score = np.where(allowed, score, np.inf)
        order = np.argsort(score, kind="stable")
        choice = order[0]
        if randomised and index == 0:
            choice = rng.integers(n)
        elif randomised and rng.random() < noise and np.isfinite(score[order[1:2]]).any():
            choice = order[1]
        route = _extended(route, last, nodes[choice], pr)
        last = nodes[choice]
        visited[choice] = True
        tour.append(choice)
    return np.asarray(tour)


def _empty_route() -> dict:
    return {"size": 0, "clock": 0.0, "metres": 0.0, "served": 0.0, "waited": 0.0, "late": 0}


def _extended(route: dict, last, node, pr: Problem) -> dict:
    """``route`` (scalars, or arrays over candidate ``node``s) with ``node`` appended."""
    leg = pr.travel[last, node]
    s = pr.window_start[node]
    arrival = np.maximum(0.0, s - leg) + leg if route["size"] == 0 else route["clock"] + leg
    start = np.maximum(arrival, s)
    return {"size": route["size"] + 1, "clock": start + pr.service[node],
            "metres": route["metres"] + pr.distances[last, node],
            "served": route["served"] + pr.service[node],
            "waited": route["waited"] + start - arrival,
            "late": route["late"] + (start > pr.tolerance_end[node] + EPS)}


def _feasible_next(route: dict, last, nodes, pr: Problem) -> np.ndarray:
    """Whether appending each of ``nodes`` keeps the route feasible (windows and battery)."""
    grown = _extended(route, last, nodes, pr)
    flight = (grown["metres"] + pr.distances[nodes, 0]) / pr.speed
    battery = flight / pr.cruise_limit + (grown["served"] + grown["waited"]) / pr.hover_limit
    return (grown["late"] == 0) & (battery <= 1.0 + EPS)


def adaptive_rate(fitness, f_max: float, f_avg: float, high: float, low: float):
    """Formula (15): ``high`` below the average fitness, falling linearly to ``low`` at the
    best; ``high`` for a converged population."""
    spread = f_max - f_avg
    if spread <= 0:
        return np.full(np.shape(fitness), high)
    return np.where(fitness >= f_avg, high - (high - low) * (fitness - f_avg) / spread, high)


def order_crossover(parent1: np.ndarray, parent2: np.ndarray, a: int, b: int) -> np.ndarray:
    """Davis' OX child (n,): parent 1's positions a..b kept, the others filled from position
    b + 1 on (wrapping) with parent 2's remaining genes in its order from position b + 1."""
    n = len(parent1)
    kept = np.zeros(n, bool)
    kept[parent1[a:b + 1]] = True
    donors = np.roll(parent2, -(b + 1))
    child = parent1.copy()
    child[(np.arange(n - (b - a + 1)) + b + 1) % n] = donors[~kept[donors]]
    return child


@dataclasses.dataclass(frozen=True)
class Run:
    """What one run returns.

    Attributes:
        tour: (n,) best tour. cost: its penalised cost, yuan.
        routes: its routes (node indices 1..n).
        best_history: (G + 1,) best penalised cost per generation.
        evaluations: tours decoded.
    """

    tour: np.ndarray
    cost: float
    routes: list[list[int]]
    best_history: np.ndarray
    evaluations: int


def initial_population(rng: np.random.Generator, pr: Problem, population: int,
                       seeded: int) -> np.ndarray:
    """(population, n) tours: ``seeded`` NNC tours (the first the plain rule), then random."""
    nnc = [nnc_tour(rng, pr, randomised=k > 0) for k in range(seeded)]
    rest = [rng.permutation(pr.n) for _ in range(population - seeded)]
    return np.asarray(nnc + rest)


def run(pr: Problem, seed: int, *, population: int = 300, generations: int = 200,
        generation_gap: float = 0.9, tournament: int = 2, nnc_share: float = 0.1,
        rates=(0.9, 0.6, 0.5, 0.1)) -> Run:
    """One GA run (the ``hybrid`` variant) with NumPy's PCG64 generator seeded by ``seed``.

    Args:
        rates: (pc1, pc2, pm1, pm2) of formula (15).
    """
    rng = np.random.default_rng(seed)
    pc1, pc2, pm1, pm2 = rates
    offspring = int(round(generation_gap * population))
    pairs = (offspring + 1) // 2
    pop = initial_population(rng, pr, population, max(1, int(round(nnc_share * population))))
    cost = split_costs(pop, pr)
    history, evaluations = [cost.min()], population
    for _ in range(generations):
        fitness = -cost
        f_max, f_avg = fitness.max(), fitness.mean()
        entrants = rng.integers(0, population, (2 * pairs, tournament))
        parents = entrants[np.arange(2 * pairs), np.argmin(cost[entrants], axis=1)]
        parents = parents.reshape(pairs, 2)
        f1, f2 = fitness[parents[:, 0]], fitness[parents[:, 1]]
        cross = rng.random(pairs) < adaptive_rate(np.maximum(f1, f2), f_max, f_avg, pc1, pc2)
        segments = np.sort(rng.integers(0, pr.n, (pairs, 2, 2)), axis=2)
        children = []
        for k, (i, j) in enumerate(parents):
            p1, p2 = pop[i], pop[j]
            if cross[k]:
                children += [order_crossover(p1, p2, *segments[k, 0]),
                             order_crossover(p2, p1, *segments[k, 1])]
            else:
                children += [p1.copy(), p2.copy()]
        children = np.asarray(children[:offspring])
        origin = np.stack([f1, f2], axis=1).reshape(-1)[:offspring]
        mutate = np.flatnonzero(rng.random(offspring) < adaptive_rate(origin, f_max, f_avg,
                                                                       pm1, pm2))
        i = rng.integers(0, pr.n, len(mutate))
        j = (i + rng.integers(1, pr.n, len(mutate))) % pr.n
        children[mutate, i], children[mutate, j] = children[mutate, j], children[mutate, i]
        elite = np.argsort(cost, kind="stable")[:population - offspring]
        pop = np.concatenate([pop[elite], children])
        cost = np.concatenate([cost[elite], split_costs(children, pr)])
        history.append(cost.min())
        evaluations += offspring
    winner = int(np.argmin(cost))
    best_cost, routes = split_tour(pop[winner], pr)
    return Run(tour=pop[winner], cost=best_cost, routes=routes, best_history=np.asarray(history),
               evaluations=evaluations)
