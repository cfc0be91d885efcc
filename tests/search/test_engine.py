"""The memetic engine: reproducible alone, in a batch and across chunkings; exact reports."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxga
from jaxga.ga.decode import routes_of
from jaxga.ga.instance import make_instance
from jaxga.params import Config, params_from_scenario, variant_ga_params, with_overrides
from jaxga.search import engine
from jaxga.search.config import SearchConfig
from jaxga.solve import run_key
from tests.search.conftest import oracle

SEARCH = SearchConfig(population=4, children=2, neighbours=5, max_moves=15, route_points=10,
                      nnc_share=0.5)
CONFIG = Config(policy="wait", generations=3, max_routes=4, search=SEARCH)


def _runs(distances):
    """Each run: generation 0, then generations as chunks of 2 then 2 (the last one partial,
    as ``config.generations`` is 3) and as one chunk of 4; both results."""
    ga = variant_ga_params("hybrid")

    def one(key, params):
        inst = make_instance(distances, params)
        state = engine.init(key, inst, ga, CONFIG)
        done = jnp.zeros((), jnp.int32)
        half, first = engine.advance(state, done, inst, ga, CONFIG, 2)
        _, second = engine.advance(half, done + 2, inst, ga, CONFIG, 2)
        _, whole = engine.advance(state, done, inst, ga, CONFIG, 4)
        chunked = jax.tree.map(lambda a, b: jnp.concatenate([a, b]) if a.ndim and a.shape[0] == 2
                               else b, first, second)
        return chunked, whole

    return jax.jit(jax.vmap(one))


def test_run_alone_equals_run_in_batch_and_chunking_changes_nothing(open20):
    """A run alone and inside a batch of 3 (other seeds, other parameters) gives bit-identical
    chunks; chunks of 2 + 2 generations equal one chunk of 4; the best never rises; the
    reported best plan costs what the oracle says; other seeds and parameters differ."""
    distances = jaxga.flight_map(open20).distances
    base = params_from_scenario(open20)
    others = [with_overrides(base, {"speed": 1.5}), with_overrides(base, {"fleet": 2.0})]

    def stack(ps):
        return jax.tree.map(lambda *x: jnp.stack([jnp.asarray(v, jnp.float32) for v in x]), *ps)

    run = _runs(distances)
    alone = jax.tree.map(np.asarray, run(jax.vmap(run_key)(jnp.array([3])), stack([base])))
    batch = jax.tree.map(np.asarray, run(jax.vmap(run_key)(jnp.array([5, 3, 8])),
                                         stack([others[0], base, others[1]])))
    chunked, whole = alone
    for a, b in zip(jax.tree.leaves(alone), jax.tree.leaves(batch)):
        np.testing.assert_array_equal(a[0], b[1])
    for a, b in zip(jax.tree.leaves(chunked), jax.tree.leaves(whole)):
        np.testing.assert_array_equal(a, b)
    assert (np.diff(whole.best[0]) <= 0).all()
    tour, starts = whole.tour[0], whole.starts[0]
    assert sorted(tour) == list(range(20))
    assert float(whole.cost[0]) == pytest.approx(
        oracle(distances, base, routes_of(tour, starts), "wait", open20.node_ids), rel=3e-5)
    others_whole = batch[1]
    assert (not np.array_equal(others_whole.tour[0], others_whole.tour[2])
            or others_whole.cost[0] != others_whole.cost[2])


def test_search_config_checks_name_the_field():
    """A bad SearchConfig value is refused with the field's name and the value."""
    from jaxga.errors import JaxgaError

    for field, value in [("population", 1), ("children", 0), ("screen", 0), ("wide_flexible", 0),
                         ("nnc_share", 2.0), ("route_points", 0)]:
        with pytest.raises(JaxgaError, match=f"{field}: .*{value}"):
            SearchConfig(**{field: value})
