"""The paper's hybrid GA in DEAP: the framework peer that ``peers.py`` times.

The GA of :mod:`numpy_ga` built the way a DEAP user builds it: ``creator`` types (a list
individual with a minimising fitness), a ``toolbox`` with DEAP's tournament selection
(``selTournament``, with replacement) and ordered crossover (``cxOrdered``, Goldberg's OX;
its segment spans at least two positions and child 1 keeps parent 2's segment), a one-swap
mutation (DEAP has no single-swap operator), ``selBest`` for the survivors of the generation
gap, and a hand-written generation loop, as DEAP's stock loops have neither elitism nor
per-pair rates, applying the adaptive rates of formula (15). The fitness is
:func:`numpy_ga.split_tour`, one individual at a time; as DEAP's loops do, only children
changed by crossover or mutation are decoded again.
"""

from __future__ import annotations

import dataclasses
import random

import numpy as np
from deap import base, creator, tools

import numpy_ga

creator.create("TourFitness", base.Fitness, weights=(-1.0,))
creator.create("Tour", list, fitness=creator.TourFitness)


@dataclasses.dataclass(frozen=True)
class Run:
    """What one run returns: the best tour (n,), its penalised cost (yuan) and routes (node
    indices 1..n), the best cost per generation (G + 1,) and the tours decoded."""

    tour: list[int]
    cost: float
    routes: list[list[int]]
    best_history: np.ndarray
    evaluations: int


def swap_one(individual):
    """DEAP-style mutation: swap two distinct random positions in place."""
    i = random.randrange(len(individual))
    j = (i + random.randrange(1, len(individual))) % len(individual)
    individual[i], individual[j] = individual[j], individual[i]
    return (individual,)


def toolbox_for(pr: numpy_ga.Problem) -> base.Toolbox:
    """The toolbox: individuals, fitness, selection, crossover, mutation."""
    toolbox = base.Toolbox()
    toolbox.register("indices", random.sample, range(pr.n), pr.n)
    toolbox.register("individual", tools.initIterate, creator.Tour, toolbox.indices)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    toolbox.register("evaluate", lambda ind: (numpy_ga.split_tour(ind, pr)[0],))
    toolbox.register("select", tools.selTournament, tournsize=2)
    toolbox.register("mate", tools.cxOrdered)
    toolbox.register("mutate", swap_one)
    return toolbox


def _evaluate(toolbox: base.Toolbox, individuals) -> int:
    """Decode the individuals without a valid fitness; returns how many."""
    invalid = [ind for ind in individuals if not ind.fitness.valid]
    for ind, fit in zip(invalid, map(toolbox.evaluate, invalid)):
        ind.fitness.values = fit
    return len(invalid)


def run(pr: numpy_ga.Problem, seed: int, *, population: int = 300, generations: int = 200,
        generation_gap: float = 0.9, nnc_share: float = 0.1, rates=(0.9, 0.6, 0.5, 0.1)) -> Run:
    """One GA run (the ``hybrid`` variant); Python's ``random`` and NumPy (for the NNC
    tours of :mod:`numpy_ga`) seeded by ``seed``.

    Args:
        rates: (pc1, pc2, pm1, pm2) of formula (15).
    """
    random.seed(seed)
    rng = np.random.default_rng(seed)
    pc1, pc2, pm1, pm2 = rates
    toolbox = toolbox_for(pr)
    offspring_count = int(round(generation_gap * population))
    pairs = (offspring_count + 1) // 2
    seeded = max(1, int(round(nnc_share * population)))
    pop = [creator.Tour(numpy_ga.nnc_tour(rng, pr, randomised=k > 0).tolist())
           for k in range(seeded)] + toolbox.population(n=population - seeded)
    evaluations = _evaluate(toolbox, pop)
    history = [min(ind.fitness.values[0] for ind in pop)]
    for _ in range(generations):
        fitness = np.asarray([-ind.fitness.values[0] for ind in pop])
        f_max, f_avg = fitness.max(), fitness.mean()
        offspring = list(map(toolbox.clone, toolbox.select(pop, 2 * pairs)))
        origin = np.asarray([-ind.fitness.values[0] for ind in offspring])
        pc = numpy_ga.adaptive_rate(np.maximum(origin[::2], origin[1::2]), f_max, f_avg, pc1, pc2)
        for c1, c2, rate in zip(offspring[::2], offspring[1::2], pc):
            if random.random() < rate:
                toolbox.mate(c1, c2)
                del c1.fitness.values, c2.fitness.values
        offspring = offspring[:offspring_count]
        pm = numpy_ga.adaptive_rate(origin[:offspring_count], f_max, f_avg, pm1, pm2)
        for child, rate in zip(offspring, pm):
            if random.random() < rate:
                toolbox.mutate(child)
                del child.fitness.values
        evaluations += _evaluate(toolbox, offspring)
        pop[:] = tools.selBest(pop, population - offspring_count) + offspring
        history.append(min(ind.fitness.values[0] for ind in pop))
    best = tools.selBest(pop, 1)[0]
    cost, routes = numpy_ga.split_tour(best, pr)
    return Run(tour=list(best), cost=cost, routes=routes, best_history=np.asarray(history),
               evaluations=evaluations)
