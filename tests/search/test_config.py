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


def test_route_removal_is_on_by_default_from_pool_points_on():
    """The default ``pool_steps`` (None) resolves by the problem's size: POOL_STEPS from
    POOL_POINTS points on, none below; a value given stays; solve's record holds the
    resolved value, so that a replay runs the same search."""
    from jaxga.request import check
    from jaxga.search.config import POOL_POINTS, POOL_STEPS

    default = SearchConfig()
    assert default.pool_steps is None
    assert default.for_points(POOL_POINTS - 1).pool_steps == 0
    assert default.for_points(POOL_POINTS).pool_steps == POOL_STEPS
    assert SearchConfig(pool_steps=7).for_points(POOL_POINTS).pool_steps == 7
    assert SearchConfig(pool_steps=0).for_points(10 * POOL_POINTS).pool_steps == 0
    import jaxga

    checked = check(jaxga.load_scenario("factory20-open"), variant="memetic")
    assert checked.config.search.pool_steps == 0
    from jaxga.generate import generate
    from jaxga.scenario_io import scenario_from_document

    large = scenario_from_document(generate(POOL_POINTS, 11, policy="wait").document)
    assert check(large, variant="memetic").config.search.pool_steps == POOL_STEPS
    with pytest.raises(JaxgaError, match="pool_steps: .*-1"):
        SearchConfig(pool_steps=-1)
