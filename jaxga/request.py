"""A solve request: the checked arguments of a :func:`jaxga.solve` call and their record.

:func:`check` validates every argument once, at the boundary (one-line errors naming the
argument and its value), and returns a :class:`Checked` request; :func:`record` writes the
JSON-able record that results carry and :func:`jaxga.repeat` reads back
(:func:`arguments_of`). :data:`RECORDED` is the one list of the arguments a record holds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from . import __version__
from .checkpoint import fingerprint
from .errors import JaxgaError, ParameterError
from .overrides import with_overrides
from .params import Config, GAParams, Params, params_from_scenario, variant_ga_params
from .search.config import SearchConfig
from .scenario import Scenario
from .scenario_io import load_scenario, shipped_scenarios
from .solomon import read_solomon
from .vrplib_io import read_vrplib
from .stop import AnyOf, Criterion, NoImprovement, TargetCost

MAX_SEED = 2**32 - 1
DEFAULT_CHUNK = 10  # generations per compiled call of the paper's variants
MEMETIC_CHUNK = 1  # a memetic generation is long: checks and progress after each one
DESCENT_ATTEMPTS = 3
RECORDED = ("variant", "seeds", "params", "population", "generations", "split", "policy",
            "tournament", "generation_gap", "nnc_share", "descend", "descent_attempts",
            "patience", "time_limit", "search", "chunk")
"""The :func:`jaxga.solve` arguments a request record holds (besides the scenario, the GA
parameters and the warm start), in the record's order."""

Settings = Mapping[str, Any] | Sequence[Mapping[str, float]] | None


class Checked(NamedTuple):
    """A request whose arguments passed every check."""

    seeds: np.ndarray                  # (S,) int64 seeds
    settings_shape: tuple[int, ...]    # shape of the parameter settings
    settings: list[dict[str, float]]   # one override mapping per setting, flat in C order
    run_params: list[Params]           # the parameters of each setting (float64)
    config: Config                     # the static choices (before solve() tunes the layout
                                       # and resolves the search's defaults)


def settings_list(overrides: Settings) -> tuple[tuple[int, ...], list[dict[str, float]]]:
    """The parameter settings of a batch, as (settings shape, one override dict per setting in
    C order).

    ``overrides`` is either a mapping of names to numbers or arrays, broadcast together
    (shape: the broadcast shape), or a sequence of override mappings, one per setting (shape
    (S,)); a setting leaves every parameter it does not name at the scenario's value.
    """
    if overrides is None:
        return (), [{}]
    if isinstance(overrides, Mapping):
        arrays = {}
        for name, value in overrides.items():
            try:
                arrays[name] = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ParameterError(f"parameter {name!r}: expected numbers (got {value!r})") from None
        try:
            shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
        except ValueError:
            shapes = ", ".join(f"{k}: {a.shape}" for k, a in arrays.items())
            raise ParameterError(f"parameters: value shapes do not broadcast ({shapes})") from None
        arrays = {k: np.broadcast_to(a, shape) for k, a in arrays.items()}
        return shape, [{k: float(a[i]) for k, a in arrays.items()} for i in np.ndindex(shape)]
    settings = [dict(s) for s in overrides]
    if not settings:
        raise ParameterError("parameters: the list of settings is empty")
    return (len(settings),), settings


def seed_list(seeds: int | Sequence[int], seed_start: int = 0) -> np.ndarray:
    """The seeds of a request: ``seed_start .. seed_start + seeds - 1``, or the list given."""
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise JaxgaError(f"seeds: must be at least 1 (got {seeds!r})")
        values = np.arange(seed_start, seed_start + int(seeds))
    else:
        values = np.asarray(list(seeds))
        if values.ndim != 1 or len(values) == 0 or not np.issubdtype(values.dtype, np.integer):
            raise JaxgaError(f"seeds: expected a count or a list of whole numbers (got {seeds!r})")
    values = values.astype(np.int64)
    outside = values[(values < 0) | (values > MAX_SEED)]
    if outside.size:
        raise JaxgaError(f"seeds: must lie in 0 .. {MAX_SEED} (the PRNG folds in 32 bits; "
                         f"got {int(outside[0])})")
    return values


def _positive_or_none(name: str, value: float | None) -> None:
    if value is not None and not (isinstance(value, (int, float)) and value > 0):
        raise JaxgaError(f"{name}: must be a positive number (got {value!r})")


GA_POPULATION, GA_GENERATIONS = 300, 200  # the paper's NIND and MAXGEN
MEMETIC_GENERATIONS = 50  # each makes SearchConfig.children educated children
MEMETIC_PATIENCE = 10  # generations without a better plan before a memetic run stops


def default_patience(variant: str, patience: int | None) -> int | None:
    """The stopping patience of a request: a ``memetic`` run stops once its best has not
    improved for :data:`MEMETIC_PATIENCE` generations unless ``patience`` says otherwise;
    the paper's variants run all their generations unless it is given."""
    return MEMETIC_PATIENCE if variant == "memetic" and patience is None else patience


def default_chunk(variant: str, chunk: int | None) -> int:
    """The generations per compiled call of a request: :data:`MEMETIC_CHUNK` for ``memetic``,
    whose generations each educate a batch of children (so a time limit is checked, and a
    call whose runs have all stopped ends, after every generation), else
    :data:`DEFAULT_CHUNK`, unless ``chunk`` says otherwise."""
    if chunk is not None:
        return chunk
    return MEMETIC_CHUNK if variant == "memetic" else DEFAULT_CHUNK


def engine_options(variant: str, population: int | None, generations: int | None,
                   search: SearchConfig | None) -> tuple[int, int, SearchConfig | None]:
    """(the population per run, the generations, the memetic engine's options or None) of
    a variant: the paper's GA keeps ``population`` individuals (default 300) for
    ``generations`` (default 200); ``memetic`` keeps ``search.population`` (``population``,
    when given, replaces it) for ``generations`` (default 50)."""
    if variant != "memetic":
        if search is not None:
            raise JaxgaError(f"search: options of the memetic variant, not of {variant!r} "
                             f"(got {search!r})")
        return (GA_POPULATION if population is None else population,
                GA_GENERATIONS if generations is None else generations, None)
    if search is not None and not isinstance(search, SearchConfig):
        raise JaxgaError(f"search: expected a jaxga.SearchConfig (got {search!r})")
    search = search or SearchConfig()
    if population is not None:
        search = dataclasses.replace(search, population=population)
    return (search.population, MEMETIC_GENERATIONS if generations is None else generations,
            search)


def check(scenario: Scenario, *, variant: str = "memetic", seeds: int | Sequence[int] = 1,
          seed_start: int = 0, overrides: Settings = None, population: int | None = None,
          generations: int | None = None, split: str = "optimal", policy: str | None = None,
          tournament: int = 2, generation_gap: float = 0.9, nnc_share: float = 0.1,
          time_limit: float | None = None, patience: int | None = None,
          descent_attempts: int = DESCENT_ATTEMPTS, chunk: int = DEFAULT_CHUNK,
          stop: Criterion | None = None, search: SearchConfig | None = None) -> Checked:
    """Check :func:`jaxga.solve`'s arguments (cheaply: nothing is compiled or run).

    Raises:
        JaxgaError: naming the first bad argument and its value.
    """
    _positive_or_none("time_limit", time_limit)
    _positive_or_none("patience", patience)
    for name, value in (("chunk", chunk), ("descent_attempts", descent_attempts)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise JaxgaError(f"{name}: must be a whole number >= 1 (got {value!r})")
    if stop is not None and not isinstance(stop, Criterion):
        raise JaxgaError(f"stop: expected a criterion of jaxga.stop (got {stop!r})")
    seed_values = seed_list(seeds, seed_start)
    shape, settings = settings_list(overrides)
    base = params_from_scenario(scenario)
    run_params = [with_overrides(base, s, scenario.type_names) for s in settings]
    variant_ga_params(variant)
    population, generations, search = engine_options(variant, population, generations, search)
    # More routes than points never help: the fleet's static bound stops at n.
    max_routes = min(int(max(float(p.fleet) for p in run_params)), scenario.n)
    if scenario.mixed:  # the memetic engine's rows are the fleet's UAVs, every one of them
        if variant != "memetic":
            scenario.require_single_fleet(f"the {variant} variant (the paper's GA)")
        max_routes = int(float(base.fleet))
    config = Config(population=population, generations=generations,
                    generation_gap=generation_gap, tournament=tournament, split=split,
                    policy=policy or scenario.policy, max_routes=max_routes, nnc_share=nnc_share,
                    search=search)
    return Checked(seed_values, shape, settings, run_params, config)


def scenario_source(scenario: Scenario) -> str:
    """How to load ``scenario`` again: its shipped name, or its file's absolute path."""
    if scenario.source in shipped_scenarios():
        return scenario.source
    return str(Path(scenario.source).resolve())


def record(scenario: Scenario, checked: Checked, ga: GAParams, overrides: Settings,
           initial: list[list[list[int]]], arguments: Mapping[str, Any],
           stop: Criterion | None = None) -> dict[str, Any]:
    """The JSON-able record of a request: the library version, the scenario's source and
    fingerprint, every argument of :data:`RECORDED` (``arguments`` holds those that
    ``checked`` does not resolve: seeds, parameters, policy, population, generations and the
    memetic options come from it), the GA parameters and, when there is one, the warm start
    (plans as routes of point ids), and what of ``stop`` (the call's whole criterion)
    decides where each run stops: each run's target (yuan, in the batch's shape,
    :meth:`jaxga.stop.Criterion.run_targets`) and the run's patience
    (:meth:`~jaxga.stop.Criterion.run_patience`)."""
    recorded_params = (checked.settings[0] if isinstance(overrides, Mapping)
                       and not checked.settings_shape
                       else None if overrides is None else checked.settings)
    search = checked.config.search
    shape = checked.settings_shape + (len(checked.seeds),)
    targets = None if stop is None else stop.run_targets(shape)
    values = {**arguments, "seeds": checked.seeds.tolist(), "params": recorded_params,
              "policy": checked.config.policy, "population": checked.config.population,
              "generations": checked.config.generations,
              "search": None if search is None else dataclasses.asdict(search)}
    return {
        "jaxga": __version__,
        "scenario": {"source": scenario_source(scenario), "fingerprint": scenario.fingerprint(),
                     **({} if scenario.reader is None else {"reader": scenario.reader})},
        **{name: values[name] for name in RECORDED},
        "ga_params": {k: np.asarray(v).tolist() for k, v in dataclasses.asdict(ga).items()},
        **({"initial": initial} if initial else {}),
        **({"targets": targets.reshape(shape).tolist()} if targets is not None else {}),
        **({"run_patience": patience} if (patience := stop and stop.run_patience()) else {}),
    }


def identity(request: Mapping[str, Any], chunk: int) -> str:
    """The fingerprint of everything that decides a request's results: its record without
    the time limit and the memetic search's lanes (which change how fast, never what), and
    the chunk size where a patience makes it matter (it decides where the stage ends)."""
    kept = {k: v for k, v in request.items() if k != "time_limit"}
    if kept.get("search"):
        kept["search"] = {k: v for k, v in kept["search"].items() if k != "lanes"}
    return fingerprint({**kept, "chunk": chunk if request.get("run_patience") else None})


def _search_of_its_day(search: dict) -> dict:
    """The memetic options a record ``search`` lacks, as its search ran: a record made
    before route ejection existed ran without it; one made before iterations applied several
    moves applied two, without a cap after ejection; one made before restarts existed (they
    came with the second move) ran without them and applied one move per iteration; one
    made before ``wide_flexible`` existed looked as deep under every policy (``wide``); one
    made before route removal by the pool existed ran without it."""
    day = {"eject": False, "rounds": 2, "eject_moves": None,
           "wide_flexible": search.get("wide"), "pool_steps": 0}
    if "restart" not in search:
        day.update(restart=None, rounds=1)
    return day


def arguments_of(request: Mapping[str, Any]) -> dict[str, Any]:
    """The :func:`jaxga.solve` keyword arguments of a request record (:func:`read_recorded`
    reads its scenario).

    Raises:
        JaxgaError: the record is incomplete.
    """
    try:
        # Records from before descent attempts existed made one attempt; none had a warm
        # start or the memetic variant; those from before the chunk was recorded ran every
        # variant in chunks of DEFAULT_CHUNK generations.
        values = {"descent_attempts": 1, "search": None, "chunk": DEFAULT_CHUNK, **request}
        arguments = {name: values[name] for name in RECORDED}
        arguments["overrides"] = arguments.pop("params")
        if arguments["search"] is not None:
            arguments["search"] = SearchConfig(**{**_search_of_its_day(arguments["search"]),
                                                  **arguments["search"]})
        arguments["ga_params"] = GAParams(**{k: np.asarray(v)
                                             for k, v in request["ga_params"].items()})
        if request.get("initial"):
            arguments["initial"] = request["initial"]
        stops = [TargetCost(request["targets"], rtol=0.0)  # thresholds already, rtol included
                 ] if request.get("targets") is not None else []
        if request.get("run_patience"):  # the patience option's, or a stop's
            stops.append(NoImprovement(request["run_patience"]))
        if stops:
            arguments["stop"] = AnyOf(*stops)
    except (KeyError, TypeError) as exc:
        raise JaxgaError(f"request: not a record of a solve() call (missing {exc})") from None
    return arguments


def read_source(entry: Mapping[str, Any]) -> Scenario:
    """The scenario a record's ``scenario`` entry names, read as it was: a document by its
    source, or by its ``reader`` (the options of :func:`jaxga.read_solomon` or
    :func:`jaxga.read_vrplib`); no fingerprint check.

    Raises:
        JaxgaError: the entry names no source, or an unknown reader or reader option.
    """
    try:
        source = entry["source"]
        reader = dict(entry.get("reader") or {})
    except (KeyError, TypeError, AttributeError) as exc:
        raise JaxgaError(f"request: not a record of a solve() call (missing {exc})") from None
    kind = reader.pop("format", None)
    if kind is None:
        return load_scenario(source)
    readers = {"solomon": read_solomon, "vrplib": read_vrplib}
    if kind not in readers:
        raise JaxgaError(f"request: scenario reader {kind!r} is unknown (known: "
                         f"{', '.join(readers)})")
    try:
        return readers[kind](source, **reader)
    except TypeError:
        raise JaxgaError(f"request: the {kind} reader does not take the record's options "
                         f"{sorted(reader)}") from None


def read_recorded(request: Mapping[str, Any]) -> Scenario:
    """The scenario a request record names (:func:`read_source`), checked against the
    recorded fingerprint.

    Raises:
        JaxgaError: the record names no scenario, an unknown reader, or the scenario changed.
    """
    entry = request.get("scenario") if isinstance(request, Mapping) else None
    if not isinstance(entry, Mapping) or "fingerprint" not in entry:
        raise JaxgaError("request: not a record of a solve() call (missing 'scenario')")
    scenario = read_source(entry)
    if scenario.fingerprint() != entry["fingerprint"]:
        raise JaxgaError(f"request: the scenario {entry['source']} changed since the run "
                         f"(fingerprint {scenario.fingerprint()}, recorded "
                         f"{entry['fingerprint']})")
    return scenario


Routes = Sequence[Sequence[int]]


def warm_start(scenario: Scenario, initial) -> tuple[list[list[list[int]]], np.ndarray]:
    """The warm start of a request: (its plans as routes of point ids, their giant tours
    (M, n) int32 of point indices 0..n-1, the routes concatenated).

    ``initial`` is None, a :class:`~jaxga.plan.Plan`, one route set (routes of point ids,
    depot ends optional) or a sequence of those.

    Raises:
        JaxgaError: a plan misses a point, names one twice, or names an unknown id.
    """
    if initial is None:
        return [], np.zeros((0, scenario.n), np.int32)
    if hasattr(initial, "routes") or (len(initial) and _is_route(initial[0])):
        initial = [initial]
    index_of = {int(pid): k for k, pid in enumerate(scenario.ids)}
    plans, tours = [], []
    for m, plan in enumerate(initial):
        routes = [[int(p) for p in r.points if p] for r in plan.routes] if hasattr(
            plan, "routes") else [[int(p) for p in r if p] for r in plan]
        ids = [p for r in routes for p in r]
        unknown = [p for p in ids if p not in index_of]
        if unknown or sorted(ids) != sorted(index_of):
            what = (f"names point {unknown[0]}, which the scenario lacks" if unknown else
                    "must visit every point of the scenario exactly once")
            raise JaxgaError(f"initial: plan {m + 1} {what} (got routes {routes})")
        plans.append(routes)
        tours.append([index_of[p] for p in ids])
    return plans, np.asarray(tours, np.int32)


def _is_route(item) -> bool:
    return isinstance(item, Sequence) and all(
        isinstance(p, (int, np.integer)) and not isinstance(p, bool) for p in item)
