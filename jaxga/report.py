"""Plain-text tables for the terminal: scenario summaries, distance matrices and plans."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .plan import Plan


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]], *,
                 title: str | None = None) -> str:
    """A table with a header rule; numbers right-aligned, text left-aligned."""
    cells = [[str(h) for h in headers]] + [[_cell(x) for x in row] for row in rows]
    numeric = [all(_is_number(row[c]) for row in rows) if rows else False
               for c in range(len(headers))]
    widths = [max(len(r[c]) for r in cells) for c in range(len(headers))]

    def line(row):
        return "  ".join(x.rjust(w) if num else x.ljust(w)
                         for x, w, num in zip(row, widths, numeric)).rstrip()

    out = [] if title is None else [title]
    out += [line(cells[0]), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in cells[1:]]
    return "\n".join(out)


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def _cell(x: object) -> str:
    if isinstance(x, (float, np.floating)):
        return f"{x:.2f}"
    return str(x)


def _flight_rules(g) -> list[str]:
    """The grid's optional rules of flight, as short phrases (none when all are defaults)."""
    rules = [] if g.paths == "grid" else [f"{g.paths} paths"]
    if g.min_altitude is not None or g.max_altitude is not None:
        low = "0" if g.min_altitude is None else f"{g.min_altitude:g}"
        high = "top" if g.max_altitude is None else f"{g.max_altitude:g}"
        rules.append(f"altitude {low}-{high} m")
    if g.max_turn is not None:
        rules.append(f"turns over {g.max_turn:g} deg cost {g.turn_metres:g} m")
    return rules


_RATE_UNITS = (("fixed", "yuan/UAV"), ("flight_per_m", "yuan/m"), ("hover_per_s", "yuan/s"))


def _fleet_line(size: int, f, name: str | None = None) -> str:
    """A fleet's or a UAV type's line of the summary."""
    return (f"{'fleet' if name is None else 'type':<11}{'' if name is None else name + ': '}"
            f"{size} UAVs at {f.speed:g} m/s; battery: {f.cruise_limit:g} s flight, "
            f"{f.hover_limit:g} s hover" + ("" if f.capacity is None else
                                            f"; capacity {f.capacity:g}"))


def scenario_summary(scenario) -> str:
    """The scenario's map, fleet, costs and points as text."""
    g, f, c = scenario.grid, scenario.fleet, scenario.costs
    if g is not None:
        kinds = [ob.kind for ob in g.obstacles]
        where = (f"grid       {g.shape[0]} x {g.shape[1]} x {g.shape[2]} cells of "
                 f"{g.resolution:g} m, {g.connectivity}-connected; "
                 f"{kinds.count('building')} building(s), {kinds.count('no_fly')} no-fly zone(s)"
                 + "".join(f"; {part}" for part in _flight_rules(g)))
    else:
        where = ("map        none: straight-line distances between the positions"
                 if scenario.metric == "euclidean" else "map        none: a given distance matrix")
    depot = "-" if scenario.depot is None else scenario.depot.tolist()
    positions = scenario.positions if scenario.positions is not None else [()] * scenario.n
    centres = ([f"depot      {depot}"] if not scenario.centres else
               [f"centre     {k.id}: {k.position.tolist()}" for k in scenario.centres])
    fleets = ([_fleet_line(f.size, f)] if not scenario.uav_types else
              [_fleet_line(t.size, t, t.name) + "; " + ", ".join(
                  f"{n} at {k}" for k, n in t.count.items())
               + "".join(f"; {getattr(t, r):g} {unit}" for r, unit in _RATE_UNITS
                         if getattr(t, r) is not None)
               for t in scenario.uav_types])
    flying = [f"in flight  {u.label} ({u.uav_type} home to {u.centre}): at "
              f"{', '.join(f'{x:g}' for x in u.position)}, ready {u.ready:g} s, "
              f"{100 * u.battery_used:.1f} % of its battery used"
              + ("; out of service" if u.out_of_service else "") for u in scenario.in_flight]
    lines = [
        f"scenario   {scenario.name}  ({scenario.source})",
        where,
        *centres,
        *fleets,
        *flying,
        f"costs      {c.fixed:g} yuan/UAV, {c.flight_per_m:g} yuan/m, {c.hover_per_s:g} yuan/s "
        f"inspecting; early {c.early_per_s:g} yuan/s, late {c.late_per_s:g} yuan/s",
        f"timing     policy {scenario.policy}"
        + (f"; no take-off before {scenario.start:g} s" if scenario.start else ""),
        "",
    ]
    loaded = scenario.load is not None
    typed = scenario.point_types or [None] * scenario.n
    rows = [
        [int(i), ", ".join(f"{x:g}" for x in p) or "-", f"[{w[0]:g}, {w[1]:g}]",
         f"[{t[0]:g}, {t[1]:g}]", float(a)] + ([float(q)] if loaded else [])
        + ([", ".join(k or ("any",))] if scenario.point_types else [])
        for i, p, w, t, a, q, k in zip(scenario.ids, positions, scenario.windows,
                                       scenario.tolerances, scenario.service, scenario.loads,
                                       typed)
    ]
    table = format_table(["id", "position (m)", "window (s)", "tolerance (s)", "service (s)"]
                         + (["load"] if loaded else [])
                         + (["types"] if scenario.point_types else []),
                         rows, title=f"{scenario.n} inspection points")
    return "\n".join(lines) + table


def distance_table(labels: Sequence[object], distances: np.ndarray) -> str:
    """The distance matrix (metres, one decimal) with the nodes' labels (their ids, a
    centre's id) on both axes."""
    rows = [[i] + [f"{d:.1f}" for d in row] for i, row in zip(labels, distances)]
    return format_table(["m"] + [str(i) for i in labels], rows,
                        title="A* distances (m), depot = 0")


def route_text(route) -> str:
    """A route as ``0-2-16-0``; one that begins in flight as ``air-2-16-0``."""
    points = "-".join(map(str, route.points))
    return points if route.uav is None else "air" + points[1:]


def plan_report(plan: Plan) -> str:
    """The plan's routes, per-UAV figures, schedule, cost split and violations as text."""
    out = []
    loaded = any(r.load > 0 for r in plan.routes)
    named = any(r.centre is not None for r in plan.routes)
    flying = any(r.uav is not None for r in plan.routes)  # routes of UAVs in flight: labels
    route_rows = [
        [k + 1] + ([r.uav or "-"] if flying else []) + ([r.centre, r.uav_type] if named else [])
        + [route_text(r), r.distance, r.depart, r.return_, r.flight_s,
           r.hover_s, f"{100 * r.battery:.1f} %"] + ([r.load] if loaded else [])
        for k, r in enumerate(plan.routes)
    ]
    out.append(format_table(
        ["uav"] + (["in flight"] if flying else []) + (["centre", "type"] if named else [])
        + ["route", "distance (m)", "depart (s)", "return (s)", "flight (s)", "hover (s)",
           "battery"] + (["load"] if loaded else []), route_rows,
        title=f"{plan.uavs} UAV(s), policy {plan.policy}"))
    visit_rows = [
        [k + 1, v.point, v.arrival, v.start, v.wait, v.end,
         f"{v.early:.1f} early" if v.early > 0 else (f"{v.late:.1f} late" if v.late > 0 else "on time"),
         v.penalty]
        for k, r in enumerate(plan.routes) for v in r.schedule
    ]
    out.append(format_table(
        ["uav", "point", "arrival (s)", "start (s)", "wait (s)", "end (s)", "window", "penalty"],
        visit_rows, title="schedule"))
    c = plan.costs
    out.append(
        f"cost {plan.cost:.2f} yuan = fixed {c['fixed']:.2f} + flight {c['flight']:.2f} + "
        f"hover {c['hover']:.2f} + penalty {c['penalty']:.2f};  distance {plan.distance:.1f} m"
    )
    if plan.violations:
        out.append(f"INFEASIBLE: {len(plan.violations)} violation(s)")
        out += [f"  - {v.describe()}" for v in plan.violations]
    else:
        out.append("feasible: no constraint violated")
    return "\n\n".join(out)


def runs_table(result) -> str:
    """One line per run of a :class:`jaxga.result.Result`: seed, setting, cost, UAVs, distance,
    violations, convergence generation."""
    names = list(dict.fromkeys(k for setting in result.settings for k in setting))
    rows = [[r["seed"], *[f"{r['params'][k]:g}" if k in r["params"] else "-" for k in names],
             r["cost"], r["uavs"],
             r["distance"], r["violations"], r["converged_at"]] for r in result.runs()]
    return format_table(["seed", *names, "cost (yuan)", "uavs", "distance (m)", "violations",
                         "converged at"], rows,
                        title=f"{len(rows)} run(s): {result.variant}, split "
                              f"{result.config.split}, policy {result.config.policy}, "
                              f"{result.config.population} x {result.config.generations}")


def sweep_table(sweep) -> str:
    """One line per setting of a :class:`jaxga.sweep.Sweep`."""
    rows = sweep.summary_rows()
    names = list(dict.fromkeys(k for r in rows for k in r if k.startswith("param.")))
    body = [[*[f"{r[k]:g}" if k in r else "-" for k in names], r["mean_cost"], r["std_cost"],
             r["best_cost"], r["worst_cost"], r["uavs"], r["mean_distance"],
             f"{100 * r['feasible_share']:.0f} %"] for r in rows]
    headers = [k[len("param."):] for k in names] + [
        "mean cost", "std", "best", "worst", "UAVs (count x runs)", "mean distance (m)",
        "feasible"]
    r = sweep.result
    return format_table(headers, body, title=f"{sweep.mode} sweep of {r.scenario.name}: "
                        f"{len(rows)} settings x {len(r.seeds)} seeds, {r.variant}, policy "
                        f"{r.config.policy}, {r.config.population} x {r.config.generations}")


def compare_table(comparison) -> str:
    """Table 5: one line per variant (best run), with the spread over seeds and its routes."""
    rows = comparison.rows()
    body = [[r["variant"], r["converged_at"], r["uavs"], r["distance"], r["cost"],
             r["violations"], r["median_cost"], r["worst_cost"],
             " ".join(f"{u}x{c}" for u, c in r["uav_counts"].items())] for r in rows]
    table = format_table(
        ["variant", "converged at", "UAVs", "distance (m)", "cost", "violations", "median cost",
         "worst cost", "UAVs over seeds"], body,
        title="GA variants (best run of each; median and worst over seeds)")
    routes = [f"{r['variant']:>7}: " + "  ".join(r["routes"]) for r in rows]
    return table + "\n\nbest routes\n" + "\n".join(routes)
