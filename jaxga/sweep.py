"""Sensitivity sweeps: many parameter settings x many seeds in one batched call (docs/cli.md).

``one-at-a-time`` varies each parameter alone around the scenario's values, as the paper's
Tables 6-9 do; ``grid`` runs the full product. Either way every run of the sweep goes through
one compiled program.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ParameterError
from .overrides import override_name, with_overrides
from .params import params_from_scenario
from .scenario_io import load_scenario
from .result import Result
from .solve import solve
from .stats import summarise

MODES = ("one-at-a-time", "grid")


def swept_values(values: Mapping[str, Sequence[float]]) -> dict[str, list[float]]:
    """The values of a sweep as plain lists of floats, checked: known names, at least one
    parameter, at least one value each."""
    if not values:
        raise ParameterError("sweep: no parameter to vary")
    clean: dict[str, list[float]] = {}
    for name, vals in values.items():
        override_name(name)  # (a type's name is checked with the scenario's types)
        vals = [float(v) for v in np.atleast_1d(np.asarray(vals, dtype=float))]
        if not vals:
            raise ParameterError(f"parameter {name!r}: no value to try")
        clean[name] = vals
    return clean


def sweep_settings(values: Mapping[str, Sequence[float]], mode: str = "one-at-a-time",
                   base: Mapping[str, float] | None = None) -> list[dict[str, float]]:
    """The settings of a sweep, each a mapping of overrides.

    Args:
        values: parameter name -> the values to try.
        mode: ``one-at-a-time`` (one setting per value of each parameter, the others left at
            ``base``/the scenario) or ``grid`` (the product of all values).
        base: overrides applied to every setting (a setting's own value wins).

    Examples:
        >>> sweep_settings({"speed": [0.5, 1.0], "service": [30]})
        [{'speed': 0.5}, {'speed': 1.0}, {'service': 30.0}]
        >>> len(sweep_settings({"speed": [0.5, 1.0], "service": [30, 40]}, "grid"))
        4
    """
    if mode not in MODES:
        raise ParameterError(f"mode: must be one of {', '.join(MODES)} (got {mode!r})")
    clean = swept_values(values)
    base = dict(base or {})
    if mode == "one-at-a-time":
        settings = [{name: v} for name, vals in clean.items() for v in vals]
    else:
        names = list(clean)
        settings = [dict(zip(names, combo)) for combo in itertools.product(*clean.values())]
    return [{**base, **s} for s in settings]


@dataclasses.dataclass(frozen=True, eq=False)
class Sweep:
    """A sweep's runs and their summaries.

    Attributes:
        result: the batched :class:`~jaxga.result.Result` (batch shape (settings, seeds)).
        values: parameter name -> the values tried.
        mode: ``one-at-a-time`` or ``grid``.
        varied: for each setting, the parameters it varies (the document's ``params``).
    """

    result: Result
    values: dict[str, list[float]]
    mode: str
    varied: list[dict[str, float]]

    def records(self) -> list[dict[str, Any]]:
        """The tidy table: one record per (setting, seed)."""
        rows = []
        for k, run in enumerate(self.result.runs()):
            setting = k // len(self.result.seeds)
            rows.append({"setting": setting, **run, "params": dict(self.varied[setting])})
        return rows

    def settings(self) -> list[dict[str, Any]]:
        """Per setting: the parameters it varies, its runs and its summary (docs/cli.md)."""
        out = []
        seeds = len(self.result.seeds)
        records = self.result.runs()
        for k, varied in enumerate(self.varied):
            runs = records[k * seeds:(k + 1) * seeds]
            out.append({
                "params": dict(varied),
                "runs": [{key: r[key] for key in ("seed", "cost", "uavs", "distance",
                                                  "violations", "feasible", "converged_at")}
                         for r in runs],
                "summary": summarise([r["cost"] for r in runs], [r["uavs"] for r in runs],
                                     [r["feasible"] for r in runs]),
            })
        return out

    def to_json(self) -> dict[str, Any]:
        """The sweep document of docs/cli.md."""
        r = self.result
        return {
            "scenario": r.scenario.name,
            "mode": self.mode,
            "values": self.values,
            "settings": self.settings(),
            "timing": {"compile_s": r.compile_s, "run_s": r.run_s},
            "generations_done": r.generations_done,
            "config": {"variant": r.variant, **dataclasses.asdict(r.config)},
        }

    def summary_rows(self) -> list[dict[str, Any]]:
        """One flat record per setting (for the terminal table and the summary CSV)."""
        rows = []
        for k, s in enumerate(self.settings()):
            m = s["summary"]
            rows.append({
                "setting": k,
                **{f"param.{name}": v for name, v in s["params"].items()},
                "mean_cost": m["mean_cost"], "std_cost": m["std_cost"],
                "best_cost": m["best_cost"], "worst_cost": m["worst_cost"],
                "uavs": " ".join(f"{u}x{c}" for u, c in m["uavs"].items()),
                "feasible_share": m["feasible_share"],
                "mean_distance": float(np.mean([r["distance"] for r in s["runs"]])),
                "median_converged_at": float(np.median([r["converged_at"] for r in s["runs"]])),
            })
        return rows


def sweep(scenario, values: Mapping[str, Sequence[float]], *, seeds: int | Sequence[int] = 10,
          mode: str = "one-at-a-time", base: Mapping[str, float] | None = None,
          **solve_options) -> Sweep:
    """Run a sensitivity sweep as one batched :func:`~jaxga.solve.solve` call.

    Args:
        scenario: a Scenario, path or shipped name.
        values: parameter name -> values, e.g. ``{"speed": [0.5, 0.8, 1.5, 3.0]}``.
        seeds: seeds per setting.
        mode: ``one-at-a-time`` or ``grid``.
        base: overrides applied to every setting.
        **solve_options: passed to :func:`~jaxga.solve.solve` (variant, population, ...).

    Examples:
        >>> s = sweep("factory20-open", {"speed": [0.8, 3.0]}, seeds=2, variant="hybrid",
        ...           population=20, generations=4)
        >>> [row["params"] for row in s.settings()]
        [{'speed': 0.8}, {'speed': 3.0}]
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    # Every base value is checked, also those that a setting's own value replaces.
    with_overrides(params_from_scenario(scenario), base or {}, scenario.type_names)
    settings = sweep_settings(values, mode, base)
    varied = [{k: v for k, v in s.items() if k in values} for s in settings]
    result = solve(scenario, seeds=seeds, overrides=settings, **solve_options)
    return Sweep(result=result, values=swept_values(values), mode=mode, varied=varied)
