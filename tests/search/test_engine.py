"""The memetic generation: its survivor rules, the fleet floor, and the brood of
generation 0."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxga.search.survivors import candidate_cost, survivors


def test_a_restart_keeps_only_the_best_of_the_population():
    """On a restart every member of the population but its best ranks last, the children
    keep their costs; otherwise all costs stand."""
    population, children = jnp.array([3.0, 1.0, 2.0]), jnp.array([5.0, 4.0])
    np.testing.assert_array_equal(candidate_cost(population, children, jnp.array(True)),
                                  [np.inf, 1.0, np.inf, 5.0, 4.0])
    np.testing.assert_array_equal(candidate_cost(population, children, jnp.array(False)),
                                  [3.0, 1.0, 2.0, 5.0, 4.0])


def test_absent_individuals_count_in_no_diversity_and_survive_last():
    """Survivors among present and absent (infinite cost) individuals are those chosen among
    the present alone, whatever the absent are (here clones of present ones, which would
    make those look alike); where the present are too few, every one of them survives
    before any absent one, however alike the present are and however diverse the absent."""
    rng = np.random.default_rng(3)
    m, n = 12, 15
    succ = np.stack([np.concatenate([[0], rng.permutation(n + 1)[:n]]) for _ in range(m)])
    cost = rng.uniform(100.0, 200.0, m).astype(np.float32)
    absent = np.array([1, 4, 5, 9, 10])
    succ[absent] = succ[[0, 2, 3, 6, 7]]  # clones of present individuals
    cost[absent] = np.inf
    present = np.setdiff1d(np.arange(m), absent)
    for size in (3, 5, 6):
        alone = np.asarray(survivors(jnp.asarray(cost[present]), jnp.asarray(succ[present]),
                                     size))
        np.testing.assert_array_equal(
            survivors(jnp.asarray(cost), jnp.asarray(succ), size), present[alone])
    keep = np.asarray(survivors(jnp.asarray(cost), jnp.asarray(succ), 9))
    assert sorted(keep[:len(present)]) == list(present)
    # Present near-clones and absent individuals of every diversity: still present first.
    for count in (0, 1, 4):
        succ = np.stack([np.concatenate([[0], rng.permutation(n + 1)[:n]]) for _ in range(m)])
        succ[:count] = succ[0]
        succ[:count, 1] = (succ[0, 1] + np.arange(count)) % (n + 1)
        cost = np.where(np.arange(m) < count, rng.uniform(100.0, 200.0, m), np.inf)
        keep = np.asarray(survivors(jnp.asarray(cost, jnp.float32), jnp.asarray(succ), 6))
        assert sorted(keep[:count]) == list(range(count))


def test_the_fleet_floor_skips_only_ejections_that_cannot_pay(scenarios):
    """Under ``flexible`` on factory20-open (2 UAVs at least, by the diagnosis), educating
    with the fleet floor known gives exactly the results of educating with a floor that
    never binds (0, as the batch passes where it computed none). The floor is read: with a
    floor above every fleet, every feasible first optimum keeps what the education without
    ejection gives, where the ejection changes some of them."""
    import dataclasses

    import jax

    import jaxga
    from jaxga.diagnose import fleet_lower_bound
    from jaxga.ga.instance import make_instance
    from jaxga.params import Config, params_from_scenario
    from jaxga.search.config import SearchConfig
    from jaxga.search.engine import educate

    scenario = scenarios["factory20-open"]
    params = params_from_scenario(scenario)
    distances = jaxga.flight_map(scenario).distances
    floor = fleet_lower_bound(params, distances)
    assert floor == 2
    config = Config(policy="flexible", max_routes=4, search=SearchConfig())
    inst = make_instance(distances, params)
    tours = jnp.asarray(np.stack([np.random.default_rng(k).permutation(20) for k in range(8)]),
                        jnp.int32)

    def program(config):  # the floor traced: one compilation serves every floor
        jitted = jax.jit(lambda t, i: educate(t, i, config, config.search, i.weight))
        return lambda floor: jax.tree.map(np.asarray, jitted(
            tours, inst._replace(fleet_floor=jnp.int32(floor))))

    run = program(config)
    plain = run(0)
    for a, b in zip(plain, run(floor)):
        np.testing.assert_array_equal(a, b)
    searched_once = program(dataclasses.replace(
        config, search=dataclasses.replace(config.search, eject=False)))(0)
    feasible = searched_once[2] < float(inst.weight)
    assert (feasible & (searched_once[2] != plain[2])).any()
    never = run(21)
    np.testing.assert_array_equal(never[2][feasible], searched_once[2][feasible])


def test_generation_0_leaves_out_the_child_by_route_removal():
    """Where a generation educates a child by route removal, generation 0 keeps each part's
    own children: the local optima, and with an infeasible subpopulation the repairs, each
    without the last entry of its part."""
    import dataclasses

    from jaxga.search.config import SearchConfig
    from jaxga.search.engine import Brood, _own

    search = SearchConfig(children=3, pool_steps=5)
    for infeasible, expected in [(0, [0, 1, 2]), (2, [0, 1, 2, 4, 5, 6])]:
        size = (1 + (infeasible > 0)) * (search.children + 1)
        brood = Brood(*(jnp.arange(size) for _ in range(5)))
        kept = _own(brood, dataclasses.replace(search, infeasible=infeasible))
        for field in kept:
            np.testing.assert_array_equal(field, expected)
    assert _own(brood, dataclasses.replace(search, pool_steps=0)) is brood
