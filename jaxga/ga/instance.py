"""One run's problem data as JAX arrays, indexed by node (0 is the depot)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..params import VEHICLE_FIELDS, Params, Vehicles
from ..penalty import horizon, violation_weight


class Launch(NamedTuple):
    """Where and when a row's UAV begins (set by :func:`at_row`; shape () each)."""

    origin: jax.Array    # int32 matrix row it flies from
    ready: jax.Array     # seconds, the earliest it flies on
    used: jax.Array      # share of its battery already used
    airborne: jax.Array  # bool: in flight (it hovers while it waits, and flies home anyway)


class Instance(NamedTuple):
    """Everything the decoder reads, precomputed once per run.

    Per-node arrays have shape (n + 1,) with a dummy depot entry at 0.
    """

    distances: jax.Array      # (N, N) metres, N = n + 1 (more with several centres)
    travel: jax.Array | None  # (N, N) seconds of flight (None: see at_row)
    window_start: jax.Array   # (n+1,) s_i
    window_end: jax.Array     # (n+1,) e_i
    tolerance_start: jax.Array  # (n+1,) S_i
    tolerance_end: jax.Array  # (n+1,) E_i
    service: jax.Array        # (n+1,) A_i, seconds
    load: jax.Array           # (n+1,) each visit's load, units of params.capacity
    params: Params            # the run's scalars (and per-point fields, by point)
    weight: jax.Array         # () yuan per violation, see jaxga.penalty
    horizon: jax.Array        # () seconds, see jaxga.penalty
    # () int32 fewest UAVs any feasible plan needs (jaxga.diagnose.fleet_lower_bound), where
    # the batch computed it; the memetic education skips ejections that cannot pay below it.
    fleet_floor: jax.Array | None = None
    # () float32 penalised cost, yuan, at which the run stops searching: its generations
    # leave it as it is once its best costs at most this (jaxga.stop.TargetCost); None or
    # -inf: never.
    target: jax.Array | None = None
    # () int32 generations without a better best after which the run stops searching, as at
    # its target (jaxga.stop.NoImprovement); None: never.
    patience: jax.Array | None = None
    # () bool: under ``wait``, a start past its tolerance window counts from the window's end
    # for the points after it (time warp, jaxga.search.penalty); None: never.
    warp: jax.Array | None = None
    # With several centres or UAV types (jaxga.params.Vehicles): every UAV's numbers, one row
    # per row of a solution's (R, L) array, as float32 (the depot row as int32, barred as
    # bool); None for one centre and one type. The fields above then describe the first
    # UAV, and :func:`at_row` gives the instance as a row's UAV flies it.
    vehicles: Vehicles | None = None
    # The matrix row of the centre a route returns to (None: 0), and (n + 1,) bool the nodes
    # its UAV may not serve (None: any): set by :func:`at_row`.
    depot: jax.Array | None = None
    barred: jax.Array | None = None
    # Where and when the row's UAV begins (None: at its centre, from time 0): by at_row.
    launch: Launch | None = None

    @property
    def n(self) -> int:
        """Number of points."""
        return self.service.shape[0] - 1


def make_instance(distances: jax.Array, params: Params) -> Instance:
    """Build the :class:`Instance` of one run from its distances (metres) and parameters."""
    distances = jnp.asarray(distances, dtype=jnp.float32)
    vehicles = params.vehicles
    params = jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.float32), params.replace(vehicles=None))
    if vehicles is not None:
        vehicles = vehicles.replace(depot=jnp.asarray(vehicles.depot).astype(jnp.int32),
                                    origin=jnp.asarray(vehicles.origin).astype(jnp.int32),
                                    ready=jnp.asarray(vehicles.ready, jnp.float32),
                                    used=jnp.asarray(vehicles.used, jnp.float32),
                                    airborne=jnp.asarray(vehicles.airborne) > 0,
                                    kinds=jnp.asarray(vehicles.kinds).astype(jnp.int32),
                                    uav_type=jnp.asarray(vehicles.uav_type).astype(jnp.int32),
                                    barred=jnp.asarray(vehicles.barred) > 0,
                                    **{k: jnp.asarray(getattr(vehicles, k), jnp.float32)
                                       for k in VEHICLE_FIELDS})
    by_node = lambda x: jnp.concatenate([jnp.zeros((1,), x.dtype), x])  # noqa: E731
    return Instance(
        distances=distances,
        # Products with reciprocals, never divisions by a run's numbers: see docs/reliability.md.
        travel=distances * (1.0 / params.speed),
        window_start=by_node(params.window_start),
        window_end=by_node(params.window_end),
        tolerance_start=by_node(params.tolerance_start),
        tolerance_end=by_node(params.tolerance_end),
        service=by_node(params.service),
        load=by_node(params.load),
        params=params,
        weight=violation_weight(jnp, distances, params.replace(vehicles=vehicles)),
        horizon=horizon(jnp, params),
        vehicles=vehicles,
    )


def at_row(inst: Instance, row: jax.Array) -> Instance:
    """The instance as the UAV of solution row ``row`` (an int, or traced) flies it: its
    centre, its type's numbers, the points it may not serve, and flight times from its own
    speed (``travel`` is then None: legs are timed from ``distances``). ``inst`` itself
    without vehicles."""
    v = inst.vehicles
    if v is None:
        return inst
    kind = v.uav_type[row]
    params = inst.params.replace(**{k: getattr(v, k)[kind] for k in VEHICLE_FIELDS})
    params = params.replace(fixed=jnp.where(v.airborne[row], 0.0, params.fixed))  # spent
    return inst._replace(params=params, travel=None, depot=v.depot[row], barred=v.barred[row],
                         vehicles=None,
                         launch=Launch(v.origin[row], v.ready[row], v.used[row],
                                       v.airborne[row]))


def finished(cost: jax.Array, unimproved: jax.Array, inst: Instance) -> jax.Array | bool:
    """Whether a run stops searching: its population, costing ``cost`` (N,), holds its
    target (``inst.target``), or its best has not improved for ``unimproved`` () int32
    generations, ``inst.patience`` or more."""
    held = False if inst.target is None else cost.min() <= inst.target
    return held | (False if inst.patience is None else unimproved >= inst.patience)


def depot_of(inst: Instance) -> jax.Array | int:
    """The matrix row of the instance's centre (0 where it names none)."""
    return 0 if inst.depot is None else inst.depot


def origin_of(inst: Instance) -> jax.Array | int:
    """The matrix row the instance's UAV flies from (its centre where it has no launch)."""
    return depot_of(inst) if inst.launch is None else inst.launch.origin


def ready_of(inst: Instance) -> jax.Array | float:
    """Seconds, the earliest the instance's UAV flies on (0 where it has no launch)."""
    return 0.0 if inst.launch is None else inst.launch.ready


def airborne_of(inst: Instance) -> jax.Array | bool:
    """Whether the instance's UAV is in flight (False where it has no launch)."""
    return False if inst.launch is None else inst.launch.airborne


def flight_time(inst: Instance, a, b) -> jax.Array:
    """Seconds of flight from node ``a`` to node ``b`` (broadcasting) at the instance's
    speed: ``travel``, or where a row's own speed has none, the same division of
    ``distances``."""
    if inst.travel is None:
        return inst.distances[a, b] * (1.0 / inst.params.speed)
    return inst.travel[a, b]
