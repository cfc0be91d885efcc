"""A solution as padded route arrays, and its conversions to and from a giant tour.

A solution of n points is an int32 array ``(R, L)``: row r holds route r's node indices
(1..n) in visiting order, left-aligned, 0 in the empty slots after them; a row of zeros is
an unused UAV. ``R = max_routes + 1`` leaves one spare row, so that a move can open a route;
``L`` bounds the points per route (static). The giant tour of a solution concatenates its
non-empty routes in row order (HGS keeps the same pair of representations; Vidal et al.
2012): the optimal split of that tour costs at most what the routes cost.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp


def from_split(tour: jax.Array, starts: jax.Array, rows: int, slots: int) -> jax.Array:
    """The routes of a split tour.

    Args:
        tour: (n,) int32 points 0..n-1.
        starts: (n,) bool, True where a route starts (position 0 always does).
        rows: R, static; the split must have at most R routes.
        slots: L, static; every route of the split must have at most L points.

    Returns:
        (R, L) int32 node indices, 0 in empty slots.
    """
    n = tour.shape[0]
    positions = jnp.arange(n)
    row = jnp.cumsum(starts) - 1
    col = positions - jax.lax.cummax(jnp.where(starts, positions, 0))
    return jnp.zeros((rows, slots), jnp.int32).at[row, col].set(tour.astype(jnp.int32) + 1)


def to_tour(routes: jax.Array, n: int) -> tuple[jax.Array, jax.Array]:
    """The giant tour of a solution and its route starts.

    Args:
        routes: (R, L) int32 node indices.
        n: number of points (static); every point must be in exactly one route.

    Returns:
        ((n,) int32 points 0..n-1 in route order, (n,) bool True where a route starts).
    """
    flat = routes.ravel()
    first = (jnp.zeros(routes.shape, bool).at[:, 0].set(True) & (routes > 0)).ravel()
    order = jnp.argsort(flat == 0, stable=True)[:n]
    return flat[order] - 1, first[order]


def lengths(routes: jax.Array) -> jax.Array:
    """(R,) int32 points per route."""
    return (routes > 0).sum(axis=1).astype(jnp.int32)


class Where(NamedTuple):
    """Where each node sits: shape (n + 1,) each; the depot (node 0) maps to the first empty
    row at slot -1 (a move "after the depot" there opens a new route), row -1 if none."""

    row: jax.Array  # int32 row of the node's route
    col: jax.Array  # int32 slot of the node in its route


def locate(routes: jax.Array, n: int) -> Where:
    """The row and slot of every node 0..n of a solution (R, L) of n points."""
    rows, slots = routes.shape
    n_nodes = n + 1
    flat = routes.ravel()
    target = jnp.where(flat > 0, flat, n_nodes)  # empty slots scatter nowhere
    grid_row, grid_col = jnp.divmod(jnp.arange(rows * slots, dtype=jnp.int32), slots)
    empty = lengths(routes) == 0
    spare = jnp.where(empty.any(), jnp.argmax(empty), -1).astype(jnp.int32)
    row = jnp.zeros(n_nodes, jnp.int32).at[target].set(grid_row, mode="drop").at[0].set(spare)
    col = jnp.zeros(n_nodes, jnp.int32).at[target].set(grid_col, mode="drop").at[0].set(-1)
    return Where(row, col)
