"""The move estimates of the screen against the exact prices."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.instance import make_instance
from jaxga.search import screen
from jaxga.search.local_search import FAMILIES, _pairs
from jaxga.search import moves
from jaxga.search.moves import context, price
from jaxga.search.neighbours import neighbours
from jaxga.search.timing import route_costs

from ..conftest import random_problem

N, ROWS, SLOTS = 12, 5, 12


def _open_windows(params):
    """``params`` with windows and batteries that never bind and no window penalties, so that a
    move between two routes changes only metres and fixed costs."""
    far = np.full_like(params.window_start, 1e6)
    zero = np.zeros_like(far)
    return params.replace(window_start=zero, tolerance_start=zero, window_end=far,
                          tolerance_end=far, early_per_s=np.float64(0.0),
                          late_per_s=np.float64(0.0), cruise_limit=np.float64(1e7),
                          hover_limit=np.float64(1e7), fleet=np.float64(ROWS))


def _always_late(params):
    """:func:`_open_windows` with every point late from time 0 on (an agreed window of zero
    length at 0) at the problem's own late rate: no point ever waits, so a point's
    lateness moves second for second with its start."""
    return _open_windows(params).replace(window_end=np.zeros_like(params.window_end),
                                         late_per_s=params.late_per_s)


def _solution(rng):
    """A random solution (ROWS, SLOTS) of the N points on ROWS - 1 routes."""
    routes = np.zeros((ROWS, SLOTS), np.int32)
    for row, part in enumerate(np.array_split(rng.permutation(N) + 1, ROWS - 1)):
        routes[row, :len(part)] = part
    return jnp.asarray(routes)


def _variants():
    """(family, variant) of each entry of :func:`_estimates_and_gains`, in its order."""
    return [(family, extra) for family in FAMILIES for extra in family.variants]


@jax.jit
def _estimates_and_gains(routes, inst, near):
    """Per variant of each move family, (estimate, exact gain, rows) of each of its moves
    (u, v) on the solution ``routes`` (one program for them all)."""
    ctx = context(routes, N)
    est = screen.Estimator(routes, ctx, screen.schedule(routes, ctx, inst, "wait"), inst, ROWS)
    costs = route_costs(routes, inst, "wait")
    out = []
    for family in FAMILIES:
        for extra, to_depot in zip(family.variants, family.to_depot):
            u, v = _pairs(near, to_depot, False)
            rough = jax.vmap(lambda a, b: family.estimate(a, b, est, *extra))(u, v)
            proposal = jax.vmap(lambda a, b: family.propose(a, b, ctx, *extra))(u, v)
            exact = price(routes, costs, proposal, inst, "wait", ROWS)
            out.append((rough, exact.gain, exact.rows))
    return out


@pytest.mark.parametrize("seed", range(2))
def test_estimates_between_routes_are_exact_where_windows_never_bind(seed):
    """With windows, batteries and the capacity out of play, every estimate of a move between
    two routes (relocate, swap, 2-opt*, 2-opt* with a swap; opening a route and emptying
    one included) equals its exact gain: the metres and fixed costs it changes."""
    rng = np.random.default_rng(seed)
    distances, params, _ = random_problem(rng, N, capacity_share=1.0)
    inst = make_instance(distances, _open_windows(params))
    routes = _solution(rng)
    compared = opened = emptied = 0
    for rough, gain, rows in _estimates_and_gains(routes, inst, neighbours(inst, 6)):
        rough, gain, rows = np.asarray(rough), np.asarray(gain), np.asarray(rows)
        between = (rows[:, 0] != rows[:, 1]) & np.isfinite(gain)
        np.testing.assert_allclose(rough[between], gain[between], rtol=1e-5, atol=1e-4)
        compared += between.sum()
        opened += (gain[between] < -50.0).sum()  # a UAV more: -100 yuan fixed
        emptied += (gain[between] > 50.0).sum()
    assert compared > 200 and opened > 5 and emptied > 5, (compared, opened, emptied)


@pytest.mark.parametrize("seed", range(2))
def test_estimates_count_the_lateness_of_the_points_after_a_move(seed):
    """With every point late and none waiting, a move between two routes that moves single
    points (relocate of one, swap of one with one, 2-opt*, 2-opt* with a swap) shifts the
    points after each junction by the same seconds, and its estimate, which reads what the
    shift does to them from the schedule's summaries, equals its exact gain."""
    rng = np.random.default_rng(seed)
    distances, params, _ = random_problem(rng, N, capacity_share=1.0)
    assert params.late_per_s > 0
    inst = make_instance(distances, _always_late(params))
    routes = _solution(rng)
    compared = 0
    for (family, extra), (rough, gain, rows) in zip(
            _variants(), _estimates_and_gains(routes, inst, neighbours(inst, 6))):
        if family.propose in (moves.relocate, moves.swap) and extra[0] != 1:
            continue  # a segment of 2 or 3: its points after the first are not summarised
        rough, gain, rows = np.asarray(rough), np.asarray(gain), np.asarray(rows)
        between = (rows[:, 0] != rows[:, 1]) & np.isfinite(gain)
        np.testing.assert_allclose(rough[between], gain[between], rtol=1e-4, atol=1e-3)
        compared += between.sum()
    assert compared > 150, compared


def test_estimates_and_prices_of_a_run_alone_equal_those_in_a_batch():
    """A run ranks and prices its moves by the same float32 numbers alone and vmapped beside a
    run of other parameters (a speed that moves the windows' timing), bit for bit: a
    rounding difference between two close estimates or gains would change which moves it
    prices or applies, and so its results, with the batch it is in."""
    rng = np.random.default_rng(3)
    distances, params, _ = random_problem(rng, N, capacity_share=1.0)
    insts = [make_instance(distances, params),
             make_instance(distances, params.replace(speed=params.speed * 1.5))]
    solutions = [_solution(rng), _solution(rng)]
    near = neighbours(insts[0], 6)

    def estimates(routes, inst):
        return [(rough, gain) for rough, gain, _ in _estimates_and_gains(routes, inst, near)]

    alone = [jax.jit(estimates)(r, i) for r, i in zip(solutions, insts)]
    batched = jax.jit(jax.vmap(estimates))(jnp.stack(solutions),
                                           jax.tree.map(lambda *x: jnp.stack(x), *insts))
    for run, own in enumerate(alone):
        for one, both in zip(jax.tree.leaves(own), jax.tree.leaves(batched)):
            np.testing.assert_array_equal(np.asarray(one), np.asarray(both[run]))
