"""The memetic generation's survivor rule on a restart."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxga.search.engine import candidate_cost


def test_a_restart_keeps_only_the_best_of_the_population():
    """On a restart every member of the population but its best ranks last, the children
    keep their costs; otherwise all costs stand."""
    population, children = jnp.array([3.0, 1.0, 2.0]), jnp.array([5.0, 4.0])
    np.testing.assert_array_equal(candidate_cost(population, children, jnp.array(True)),
                                  [np.inf, 1.0, np.inf, 5.0, 4.0])
    np.testing.assert_array_equal(candidate_cost(population, children, jnp.array(False)),
                                  [3.0, 1.0, 2.0, 5.0, 4.0])
