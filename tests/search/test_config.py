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
