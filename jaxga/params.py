"""Numeric parameters of a problem: the knobs a sweep varies (:mod:`jaxga.overrides` names
them).

:class:`Params` is a pytree of arrays. The NumPy oracle reads it in float64; the JAX engine
traces it, so that a sweep over any field vmaps instead of recompiling. Static choices (timing
policy, split, population size) are not here.
"""

from __future__ import annotations

import dataclasses

import chex
import numpy as np

from .errors import JaxgaError
from .search.config import SearchConfig

POLICIES = ("wait", "no_wait", "flexible")
"""Timing policies of a route (docs/model.md, "Timing")."""
SPLITS = ("optimal", "greedy")
"""Route splittings of a giant tour (docs/algorithm.md, "Decoding")."""


@chex.dataclass(frozen=True)
class Vehicles:
    """The UAVs of a fleet of several centres or UAV types, as the engine flies them
    (:func:`jaxga.fleets.fleet_rows`): one row per UAV, R = the fleet's size + 1 (the last
    row a spare that may serve no point: it lets a move open a route while another empties),
    and one entry per UAV type, T. Float arrays; ``depot``, ``uav_type`` and ``kinds`` hold
    whole numbers.

    Attributes:
        depot: (R,) the matrix row of its centre.
        uav_type: (R,) the index of its type.
        barred: (R, n + 1) 1 where it may not serve the node (its type's points; every point
            for the spare; 0 at node 0).
        speed, cruise_limit, hover_limit, capacity, fixed, flight_per_m, hover_per_s: (T,)
            each type's numbers (see :class:`Params`), which ``NAME@TYPE`` overrides set.
        kinds: (K,) the first row of each kind of UAV (a centre and a type with UAVs there,
            or one UAV in flight), by which the split prices a route.
        origin: (R,) the matrix row it flies from (its centre, or its position in flight).
        ready: (R,) seconds, the earliest it may fly on.
        used: (R,) the share of its battery already used.
        airborne: (R,) 1 for a UAV in flight: its fixed cost is spent, it hovers while it
            waits to fly on, and it flies home even with no point left.
    """

    depot: chex.Array
    uav_type: chex.Array
    barred: chex.Array
    speed: chex.Array
    cruise_limit: chex.Array
    hover_limit: chex.Array
    capacity: chex.Array
    fixed: chex.Array
    flight_per_m: chex.Array
    hover_per_s: chex.Array
    kinds: chex.Array
    origin: chex.Array
    ready: chex.Array
    used: chex.Array
    airborne: chex.Array


VEHICLE_FIELDS = ("speed", "cruise_limit", "hover_limit", "capacity", "fixed", "flight_per_m",
                  "hover_per_s")
"""The fields of :class:`Params` that a UAV type sets for itself (:class:`Vehicles`)."""


@chex.dataclass(frozen=True)
class Params:
    """Numeric parameters of one run. Scalars have shape (), per-point fields shape (n,).

    Attributes:
        speed: UAV speed, m/s.
        fleet: number of UAVs available (T).
        fixed: cost per UAV used, yuan (C_e).
        flight_per_m: flight cost, yuan per metre (C_d).
        hover_per_s: hover cost, yuan per second of inspection (C_h).
        early_per_s: penalty per second started before the agreed window, yuan (theta1).
        late_per_s: penalty per second started after the agreed window, yuan (theta2).
        cruise_limit: seconds of flight a full battery allows (alpha).
        hover_limit: seconds of hover a full battery allows (delta).
        window_start: agreed window starts s_i, seconds.
        window_end: agreed window ends e_i, seconds.
        tolerance_start: tolerance window starts S_i, seconds.
        tolerance_end: tolerance window ends E_i, seconds.
        service: inspection times A_i, seconds.
        capacity: load one UAV may carry (a route over it is a violation, like the battery).
        load: what each point's visit loads onto its UAV, units of ``capacity``.
        vehicles: with several centres or UAV types, the engine's UAVs (:class:`Vehicles`;
            the scalars above are then the first type's, for what every UAV shares: the
            initial tours, the ranking of moves); None for one centre and one type.
    """

    speed: chex.Array
    fleet: chex.Array
    fixed: chex.Array
    flight_per_m: chex.Array
    hover_per_s: chex.Array
    early_per_s: chex.Array
    late_per_s: chex.Array
    cruise_limit: chex.Array
    hover_limit: chex.Array
    window_start: chex.Array
    window_end: chex.Array
    tolerance_start: chex.Array
    tolerance_end: chex.Array
    service: chex.Array
    capacity: chex.Array
    load: chex.Array
    vehicles: Vehicles | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields as float64 NumPy arrays (``vehicles`` left out), as the oracle reads
        them."""
        return {k: np.asarray(v, dtype=np.float64) for k, v in self.items() if k != "vehicles"}


def params_from_scenario(scenario) -> Params:
    """The scenario's own parameters as float64 NumPy arrays. Without a capacity, the fleet's
    ``capacity`` is the total load (at least 1), which no route exceeds. With UAV types, the
    fleet's numbers are those of the first type; with several centres or types,
    ``vehicles`` holds every UAV's (:func:`jaxga.fleets.fleet_rows`)."""
    f, c = scenario.fleet, scenario.costs
    load = scenario.loads
    first = scenario.uav_types[0] if scenario.uav_types else None
    def rate(name):  # the first UAV type's own rate, else [costs]'s
        own = None if first is None else getattr(first, name)
        return getattr(c, name) if own is None else own
    scalar = lambda x: np.asarray(x, dtype=np.float64)  # noqa: E731
    params = Params(
        speed=scalar(f.speed),
        fleet=scalar(f.size),
        fixed=scalar(rate("fixed")),
        flight_per_m=scalar(rate("flight_per_m")),
        hover_per_s=scalar(rate("hover_per_s")),
        early_per_s=scalar(c.early_per_s),
        late_per_s=scalar(c.late_per_s),
        cruise_limit=scalar(f.cruise_limit),
        hover_limit=scalar(f.hover_limit),
        window_start=scalar(scenario.windows[:, 0]),
        window_end=scalar(scenario.windows[:, 1]),
        tolerance_start=scalar(scenario.tolerances[:, 0]),
        tolerance_end=scalar(scenario.tolerances[:, 1]),
        service=scalar(scenario.service),
        capacity=scalar(max(load.sum(), 1.0) if f.capacity is None else f.capacity),
        load=scalar(load),
    )
    if not scenario.mixed:
        return params
    from .fleets import fleet_rows  # (it builds on this module)

    return params.replace(vehicles=fleet_rows(scenario, params))


@chex.dataclass(frozen=True)
class GAParams:
    """Numeric knobs of the GA itself (traced, like :class:`Params`).

    Attributes:
        crossover_high: pc1 of formula (15).
        crossover_low: pc2 of formula (15).
        mutation_high: pm1 of formula (15).
        mutation_low: pm2 of formula (15).
        crossover_fixed: crossover rate of the ``sga`` variant.
        mutation_fixed: mutation rate of the ``sga`` variant.
        nnc_weights: (3,) weights (d1, d2, d3) of the NNC rule: flight time, closeness of
            windows, urgency.
        nnc_noise: probability that a randomised NNC construction takes the runner-up
            candidate instead of the best at a step.
        nnc_init: bool (): seed the initial population with NNC tours (``hybrid``).
        adaptive: bool (): adaptive rates of formula (15) (``hybrid``, ``aga``); else the
            fixed rates (``sga``).
    """

    crossover_high: chex.Array
    crossover_low: chex.Array
    mutation_high: chex.Array
    mutation_low: chex.Array
    crossover_fixed: chex.Array
    mutation_fixed: chex.Array
    nnc_weights: chex.Array
    nnc_noise: chex.Array
    nnc_init: chex.Array
    adaptive: chex.Array


PAPER_VARIANTS = ("hybrid", "aga", "sga")
"""The GA variants of the paper's Table 5 (docs/algorithm.md)."""
VARIANTS = PAPER_VARIANTS + ("memetic",)
"""Every variant: the paper's three, and ``memetic`` (the hybrid GA with local search,
docs/algorithm.md "Memetic search")."""


def variant_ga_params(variant: str = "hybrid") -> GAParams:
    """The GA parameters of a variant: for those of Table 5, rates pc1 0.9, pc2 0.6, pm1 0.5,
    pm2 0.1 (fixed 0.9 / 0.1 for ``sga``), NNC weights (0.6, 0.3, 0.1), NNC seeding for
    ``hybrid`` only; those three are data, not a compile-time choice, and share one compiled
    program. ``memetic`` seeds with NNC as ``hybrid`` does (its own program: see
    :class:`Config`'s ``search``)."""
    if variant not in VARIANTS:
        raise JaxgaError(f"variant: must be one of {', '.join(VARIANTS)} (got {variant!r})")
    f = lambda x: np.asarray(x, dtype=np.float32)  # noqa: E731
    return GAParams(crossover_high=f(0.9), crossover_low=f(0.6), mutation_high=f(0.5),
                    mutation_low=f(0.1), crossover_fixed=f(0.9), mutation_fixed=f(0.1),
                    nnc_weights=f([0.6, 0.3, 0.1]), nnc_noise=f(0.2),
                    nnc_init=np.asarray(variant in ("hybrid", "memetic")),
                    adaptive=np.asarray(variant != "sga"))


@dataclasses.dataclass(frozen=True)
class Config:
    """Static choices: each fixes a shape or a branch, so each value compiles its own program
    (but ``generations``, which the programs take as a traced number: :meth:`program`).

    Attributes:
        population: NIND, individuals per run.
        generations: MAXGEN, generations per run (generation 0 is the initial population).
        generation_gap: GGAP, the share of the population replaced by offspring each
            generation; the best ``population - round(gap * population)`` survive.
        tournament: tournament size.
        split: ``optimal`` or ``greedy`` route splitting.
        policy: timing policy, ``wait``, ``no_wait`` or ``flexible``.
        max_routes: static upper bound on the fleet size of every run of a batch.
        nnc_share: share of the initial population built by NNC when the run's GA parameters
            ask for NNC seeding (``hybrid``).
        max_route_points: static bound on the points per route in the optimal split (None:
            none); :func:`jaxga.solve` sets it from the batteries when they bind.
        decode_tile: tours of a run decoded together in one pass of the split's loop (None:
            all of them at once). It changes no result, only speed: on CPU,
            :func:`jaxga.solve` sets it from :func:`jaxga.ga.decode.tile_size`.
        run_tile: memetic runs of a device advanced together, vmapped, in one pass of a
            ``lax.map`` over its runs (None: all of them at once; 1: one at a time,
            unbatched). It changes no result, only speed: the local search is a
            ``while_loop`` that, vmapped, runs until the slowest of its children and runs is
            done, and a run at its target is skipped only when advanced alone, so on CPU,
            where the lanes are few, :func:`jaxga.solve` advances one run at a time.
        search: the memetic engine's options (:mod:`jaxga.search`); None: the paper's GA
            (:mod:`jaxga.ga.engine`).
    """

    population: int = 300
    generations: int = 200
    generation_gap: float = 0.9
    tournament: int = 2
    split: str = "optimal"
    policy: str = "wait"
    max_routes: int = 5
    nnc_share: float = 0.1
    max_route_points: int | None = None
    decode_tile: int | None = None
    run_tile: int | None = None
    search: SearchConfig | None = None

    def __post_init__(self):
        checks = [
            ("population", self.population, isinstance(self.population, int) and self.population >= 2,
             "a whole number >= 2"),
            ("generations", self.generations,
             isinstance(self.generations, int) and self.generations >= 0, "a whole number >= 0"),
            ("generation_gap", self.generation_gap, 0 < self.generation_gap <= 1, "in (0, 1]"),
            ("tournament", self.tournament, isinstance(self.tournament, int) and self.tournament >= 1,
             "a whole number >= 1"),
            ("split", self.split, self.split in SPLITS, " or ".join(map(repr, SPLITS))),
            ("policy", self.policy, self.policy in POLICIES, ", ".join(map(repr, POLICIES))),
            ("max_routes", self.max_routes, isinstance(self.max_routes, int) and self.max_routes >= 1,
             "a whole number >= 1"),
            ("nnc_share", self.nnc_share, 0 <= self.nnc_share <= 1, "in [0, 1]"),
            ("max_route_points", self.max_route_points, self.max_route_points is None or (
                isinstance(self.max_route_points, int) and self.max_route_points >= 1),
             "None or a whole number >= 1"),
            ("decode_tile", self.decode_tile, self.decode_tile is None or (
                isinstance(self.decode_tile, int) and self.decode_tile >= 1),
             "None or a whole number >= 1"),
            ("run_tile", self.run_tile, self.run_tile is None or (
                isinstance(self.run_tile, int) and self.run_tile >= 1),
             "None or a whole number >= 1"),
        ]
        for name, value, ok, what in checks:
            if not ok:
                raise JaxgaError(f"{name}: must be {what} (got {value!r})")
        if self.offspring < 1:
            raise JaxgaError(
                f"generation_gap: {self.generation_gap!r} of a population of {self.population} "
                "replaces no individual"
            )

    def program(self) -> Config:
        """The options as the compiled programs see them: without ``generations``, which they
        take as a traced number, so that runs of other lengths share one program."""
        return dataclasses.replace(self, generations=0)

    @property
    def offspring(self) -> int:
        """Children made each generation."""
        return int(round(self.generation_gap * self.population))

    @property
    def elites(self) -> int:
        """Individuals carried over unchanged each generation."""
        return self.population - self.offspring

    @property
    def seeded(self) -> int:
        """Individuals of the initial population built by NNC in NNC-seeded runs."""
        if self.nnc_share == 0:
            return 0
        return max(1, int(round(self.nnc_share * self.population)))
