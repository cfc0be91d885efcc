"""UAVs in flight and a plan's start time: the scenario document, the oracle's schedule from
where a UAV is, and the engine's rows (docs/replan.md)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxga
from jaxga.errors import ScenarioError
from jaxga.fleets import fleet_uavs
from jaxga.ga.decode import routes_of, split_optimal
from jaxga.ga.instance import make_instance
from jaxga.params import params_from_scenario
from jaxga.scenario_io import scenario_from_document
from tests.conftest import assert_rows_priced_as_oracle, row_oracle

FLYING = [{"label": "UAV 2", "position": [30.0, 20.0, 5.0], "ready": 340.0,
           "battery_used": 0.3},
          {"label": "UAV 3", "position": [60.0, 40.0, 5.0], "ready": 300.0,
           "battery_used": 0.85, "out_of_service": True}]


def flying_document(flying=FLYING, start=300.0, policy="wait"):
    """factory20-open at ``start`` seconds with UAVs in flight."""
    document = jaxga.load_scenario("factory20-open").to_document()
    document["timing"] = {"policy": policy, "start": start}
    document["fleet"]["in_flight"] = flying
    return document


def test_in_flight_uavs_read_back_from_their_document():
    scenario = scenario_from_document(flying_document())
    assert scenario.mixed and scenario.start == 300.0
    assert [u.label for u in scenario.in_flight] == ["UAV 2", "UAV 3"]
    assert scenario.node_labels[-1] == "UAV 3 (in flight)"
    np.testing.assert_array_equal(scenario.node_positions[-1], [60.0, 40.0, 5.0])
    again = scenario_from_document(scenario.to_document())
    assert again.fingerprint() == scenario.fingerprint()
    assert fleet_uavs(scenario)[:3] == [(0, 0, 0), (0, 0, 1), (0, 0, None)]


@pytest.mark.parametrize("change, message", [
    (lambda d: d["fleet"]["in_flight"][0].update(ready=100.0),
     "fleet.in_flight[0].ready: must be at least 300"),
    (lambda d: d["fleet"]["in_flight"][0].update(battery_used=1.5),
     "fleet.in_flight[0].battery_used: must be at most 1"),
    (lambda d: d["fleet"]["in_flight"][1].update(label="UAV 2"),
     "fleet.in_flight[1].label: duplicate label"),
    (lambda d: d["fleet"]["in_flight"][0].update(type="heavy"),
     "fleet.in_flight[0].type: must be one of 'default'"),
    (lambda d: d["fleet"]["in_flight"][0].update(position=[30.0, 20.0]),
     "fleet.in_flight[0].position: expected an array of 3 numbers"),
    (lambda d: d["fleet"]["in_flight"][0].update(position=[30.0, 20.0, 500.0]),
     "UAV 2 (in flight): position [30.0, 20.0, 500.0] is outside the grid"),
    (lambda d: d["fleet"]["in_flight"].extend([{"position": [1.0, 1.0, 1.0]}] * 4),
     "more UAVs of type 'default' in flight home to 'depot' than stand there (5)"),
    (lambda d: d["timing"].update(start=-1.0), "timing.start: must be at least 0"),
    (lambda d: d["fleet"]["in_flight"][0].update(out_of_service=1),
     "fleet.in_flight[0].out_of_service: expected true or false"),
])
def test_bad_in_flight_entries_name_the_field(change, message):
    document = flying_document([dict(u) for u in FLYING])
    change(document)
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("(", r"\(")
                       .replace(")", r"\)").replace("]", r"\]")):
        scenario_from_document(document)


def test_the_oracle_flies_a_uav_on_from_where_it_is():
    """A UAV in flight takes no fixed cost, leaves its position no earlier than ``ready``,
    hovers until then on its battery, and flies home even with nothing left; a UAV on the
    ground takes off no earlier than the start."""
    scenario = scenario_from_document(flying_document())
    plan = jaxga.evaluate(scenario, [[15, 12, 9], [2, 16]],
                          vehicles=[("depot", "default", "UAV 2"), ("depot", "default")])
    flown, grounded, home = plan.routes
    assert (flown.uav, grounded.uav, home.uav) == ("UAV 2", None, "UAV 3")
    assert home.points == (0, 0) and home.schedule == ()
    assert grounded.depart >= 300.0 and flown.depart >= 340.0
    fm = jaxga.flight_map(scenario)
    d, speed = fm.distances, scenario.fleet.speed
    a, b, c = (scenario.ids.tolist().index(p) + 1 for p in (15, 12, 9))
    assert flown.distance == pytest.approx(d[scenario.flight_node(0), a] + d[a, b] + d[b, c]
                                           + d[c, 0], rel=1e-9)
    hovered = flown.depart - 340.0 + sum(v.wait for v in flown.schedule)
    assert flown.battery == pytest.approx(0.3 + flown.distance / speed / scenario.fleet.cruise_limit
                                          + (hovered + 120.0) / scenario.fleet.hover_limit)
    assert home.battery == pytest.approx(0.85 + d[scenario.flight_node(1), 0] / speed
                                         / scenario.fleet.cruise_limit)
    assert plan.costs["fixed"] == scenario.costs.fixed  # the grounded UAV's only
    assert plan.uavs == 3


@pytest.mark.parametrize("policy", ["wait", "no_wait", "flexible"])
def test_the_engine_flies_each_row_from_where_its_uav_is(policy):
    """Random routes in random rows, some left empty: the JAX cost of each row equals the
    oracle's penalised cost of its route flown by that UAV (an empty row of a UAV in flight:
    its flight home; a UAV out of service: a violation per point it serves)."""
    scenario = scenario_from_document(flying_document(policy=policy))
    assert_rows_priced_as_oracle(scenario, params_from_scenario(scenario), policy, 3,
                                 every_row=False)


@pytest.mark.parametrize("policy", ["wait", "no_wait", "flexible"])
def test_the_split_prices_each_route_as_the_uav_of_its_kind_flies_it(policy):
    """Prins' split of random tours, as one UAV in flight or one on the ground flies every
    route: its cost is the oracle's for the routes it returns. Compiled at XLA's default
    optimisation (the tests' is lower): there a scan opened at the take-off shift computed
    again, not at its candidate, lost the take-off at the ready time by an ulp (up to 4 % of
    the cost here)."""
    document = flying_document([{**u, "ready": 0.0, "battery_used": 0.6} for u in FLYING],
                               start=0.0, policy=policy)
    for p in document["points"]:  # wide tolerances: the schedules' choices matter, not faults
        p["tolerance"] = [0.0, 20000.0]
    scenario = scenario_from_document(document)
    base = params_from_scenario(scenario)
    fm = jaxga.flight_map(scenario)
    inst = make_instance(fm.distances, base)
    def one_kind(row):
        return inst._replace(vehicles=inst.vehicles.replace(kinds=jnp.array([row])))

    rng = np.random.default_rng(0)
    tours = [jnp.asarray(rng.permutation(scenario.n), jnp.int32) for _ in range(4)]
    split = jax.jit(lambda tour, one: split_optimal(tour, one, policy, 3)).lower(
        tours[0], one_kind(0)).compile(compiler_options={"xla_backend_optimization_level": 3})
    for tour in tours:
        for row in (0, 2):  # UAV 2 in flight, a UAV on the ground
            decoded = split(tour, one_kind(row))
            want = sum(row_oracle(scenario, base, fm, policy, row, part)
                       for part in routes_of(tour, decoded.starts))
            assert float(decoded.cost) == pytest.approx(want, rel=2e-6), (row, tour)
