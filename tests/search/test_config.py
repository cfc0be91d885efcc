"""SearchConfig: the memetic engine's static options, checked at the boundary (the engine's
runs are tested through solve() in tests/test_memetic.py)."""

from __future__ import annotations

import pytest

from jaxga.errors import JaxgaError
from jaxga.search.config import SearchConfig


def test_search_config_checks_name_the_field():
    """A bad SearchConfig value is refused with the field's name and the value."""
    for field, value in [("population", 1), ("children", 0), ("screen", 0), ("wide_flexible", 0),
                         ("restart", 0), ("rounds", 0), ("eject_moves", -1),
                         ("nnc_share", 2.0), ("route_points", 0)]:
        with pytest.raises(JaxgaError, match=f"{field}: .*{value}"):
            SearchConfig(**{field: value})


def test_route_removal_is_on_by_default_from_pool_points_on_short_routes():
    """The default ``pool_steps`` (None) resolves by the problem's size and its routes'
    length: POOL_STEPS from POOL_POINTS points on where a route holds at most
    POOL_ROUTE_POINTS, none otherwise; a value given stays; solve resolves it for the
    route length it sets (a generated factory of 100 points: routes of a few points; the
    same factory with batteries and windows that bound no route: n slots), so that its
    record, and a replay, hold the value that ran."""
    import jaxga
    from jaxga.request import check
    from jaxga.search.config import POOL_POINTS, POOL_ROUTE_POINTS, POOL_STEPS
    from jaxga.solve import _tuned

    default = SearchConfig()
    assert default.pool_steps is None
    assert default.for_problem(POOL_POINTS - 1, 8).pool_steps == 0
    assert default.for_problem(POOL_POINTS, POOL_ROUTE_POINTS).pool_steps == POOL_STEPS
    assert default.for_problem(POOL_POINTS, POOL_ROUTE_POINTS + 1).pool_steps == 0
    assert SearchConfig(pool_steps=7).for_problem(POOL_POINTS, 8).pool_steps == 7
    assert SearchConfig(pool_steps=0).for_problem(10 * POOL_POINTS, 8).pool_steps == 0
    from jaxga.generate import generate
    from jaxga.scenario_io import scenario_from_document

    def resolved(document):
        scenario = scenario_from_document(document)
        checked = check(scenario, variant="memetic")
        assert checked.config.search.pool_steps is None
        config = _tuned(checked.config, checked.run_params, jaxga.flight_map(scenario).distances,
                        1, scenario.n)
        return config.search.slots(scenario.n, config.max_route_points), config.search.pool_steps

    document = generate(POOL_POINTS, 11, policy="wait").document
    slots, steps = resolved(document)
    assert slots <= POOL_ROUTE_POINTS and steps == POOL_STEPS
    document["fleet"].update(cruise_limit=1e9, hover_limit=1e9)
    for point in document["points"]:
        point["tolerance"] = [0.0, 1e7]
    assert resolved(document) == (POOL_POINTS, 0)
    with pytest.raises(JaxgaError, match="pool_steps: .*-1"):
        SearchConfig(pool_steps=-1)
