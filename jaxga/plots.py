"""Charts: the route map, the convergence curve and the schedule (written as PNG files).

Figures are drawn on matplotlib's object API with the Agg canvas, so importing jaxga never
changes the user's pyplot backend or global state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from .errors import ScenarioError
from .grid import Box
from .plan import Plan
from .scenario import Centre

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b",
           "#e377c2", "#7f7f7f", "#bcbd22"]
OBSTACLE_STYLE = {"building": dict(facecolor="#b0b0b0", edgecolor="#606060"),
                  "no_fly": dict(facecolor="#f4c7c3", edgecolor="#c0392b", hatch="//")}


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    return path


# Beyond these, a route map drops the per-UAV legend and the point labels (they would hide
# the map; the plan's tables hold them).
LEGEND_ROUTES = 12
LINE_STYLES = ["-", "--", ":", "-."]  # the routes of one UAV type, told apart
CENTRE_MARKERS = ["s", "^", "D", "p", "h", "v"]  # one per security centre
LABELLED_POINTS = 50


def route_map(plan: Plan, scenario, path: str | Path, flown=()) -> Path:
    """Top view and 3D view of the factory with each UAV's flight path in its own colour.

    A scenario without a grid (docs/scenarios.md) is drawn without obstacles, as straight legs
    between its positions: a top view, and a 3D view when the positions have heights.
    ``flown``: waypoints (k, d) each UAV flew before the plan began (a re-plan's), drawn
    grey and dashed beneath.

    Raises:
        ScenarioError: the scenario has no positions (a distance matrix alone): nothing to draw.
    """
    nodes = scenario.node_positions
    if nodes is None:
        raise ScenarioError(f"route map: scenario {scenario.name!r} has distances but no "
                            "positions, so there is nothing to draw (give positions to draw it)")
    with_3d = nodes.shape[1] == 3
    fig = Figure(figsize=(15, 7) if with_3d else (8.5, 7))
    top = fig.add_subplot(1, 2, 1) if with_3d else fig.add_subplot()
    view = fig.add_subplot(1, 2, 2, projection="3d") if with_3d else None
    if scenario.grid is not None:
        _draw_obstacles(top, view, scenario.grid.obstacles)
        (x0, y0, z0), (x1, y1, z1) = (0, 0, 0), scenario.grid.extent
        z1, min_arrow = min(z1, 40), 4.0
    else:  # the points' bounding box, a little wider; the ground in 3D
        lo, hi = nodes.min(axis=0), nodes.max(axis=0)
        margin = 0.05 * max(float((hi - lo)[:2].max()), 1.0)
        x0, y0, x1, y1 = lo[0] - margin, lo[1] - margin, hi[0] + margin, hi[1] + margin
        z0, z1 = min(0.0, lo[-1]), max(hi[-1] + margin, 1.0)
        min_arrow = 0.04 * max(x1 - x0, y1 - y0)
    for k, waypoints in enumerate(flown):
        top.plot(waypoints[:, 0], waypoints[:, 1], color="#9a9a9a", lw=1.5, ls="--",
                 label="flown so far" if k == 0 else None)
        if view is not None and waypoints.shape[1] == 3:
            view.plot(waypoints[:, 0], waypoints[:, 1], waypoints[:, 2], color="#9a9a9a",
                      lw=1.0, ls="--")
    _draw_routes(top, view, plan, min_arrow, scenario.type_names)
    _draw_points(top, view, scenario)

    top.set(xlim=(x0, x1), ylim=(y0, y1), xlabel="x (m)", ylabel="y (m)", aspect="equal",
            title=f"{scenario.name}: {plan.uavs} UAVs, {plan.distance:.1f} m, "
                  f"cost {plan.cost:.2f} yuan" + ("" if plan.feasible else "  (INFEASIBLE)"))
    top.legend(loc="upper left", fontsize=8, framealpha=0.9)
    if view is not None:
        view.set(xlim=(x0, x1), ylim=(y0, y1), zlim=(z0, z1), xlabel="x (m)", ylabel="y (m)",
                 zlabel="z (m)", title="3D view")
        view.view_init(elev=35, azim=-60)
    return _save(fig, path)


def _draw_obstacles(top, view, obstacles) -> None:
    """Each obstacle in its kind's style: filled on the top view, outlined in 3D."""
    for ob in obstacles:
        style = OBSTACLE_STYLE[ob.kind]
        if isinstance(ob, Box):
            top.add_patch(Rectangle(ob.min[:2], ob.max[0] - ob.min[0], ob.max[1] - ob.min[1],
                                    alpha=0.8, **style))
            _box_3d(view, ob.min, ob.max, style["edgecolor"])
        else:
            top.add_patch(Circle(ob.center, ob.radius, alpha=0.8, **style))
            theta = np.linspace(0, 2 * np.pi, 40)
            for z in ob.z:
                view.plot(ob.center[0] + ob.radius * np.cos(theta),
                          ob.center[1] + ob.radius * np.sin(theta), z, color=style["edgecolor"],
                          lw=0.8)


def _route_styles(plan: Plan, type_names: tuple[str, ...]) -> list[tuple[str, str]]:
    """Each route's (colour, line style): its own colour; with several UAV types, its type's
    colour, and a line style of its own among the routes of that type."""
    if len(type_names) == 1:
        return [(COLOURS[k % len(COLOURS)], "-") for k in range(plan.uavs)]
    seen: dict[str, int] = {}
    styles = []
    for route in plan.routes:
        rank = seen[route.uav_type] = seen.get(route.uav_type, -1) + 1
        styles.append((COLOURS[type_names.index(route.uav_type) % len(COLOURS)],
                       LINE_STYLES[rank % len(LINE_STYLES)]))
    return styles


def _draw_routes(top, view, plan: Plan, min_arrow: float, type_names: tuple[str, ...]) -> None:
    """Each UAV's waypoints in its colour (:func:`_route_styles`), with an arrow on each leg
    longer than ``min_arrow`` metres on the top view, and a dot where a UAV in flight was
    when the plan began."""
    for k, (route, (colour, style)) in enumerate(zip(plan.routes,
                                                     _route_styles(plan, type_names))):
        waypoints = route.path if route.path is not None else np.zeros((0, 3))
        vehicle = "" if route.centre is None else f" ({route.uav_type} from {route.centre})"
        label = (f"{route.uav or f'UAV {k + 1}'}{vehicle}: {route.distance:.0f} m, "
                 f"{100 * route.battery:.0f} % battery" if plan.uavs <= LEGEND_ROUTES else None)
        top.plot(waypoints[:, 0], waypoints[:, 1], color=colour, lw=2, ls=style, label=label)
        if route.uav is not None and len(waypoints):  # where it was when the plan began
            top.scatter(*waypoints[0, :2], marker="o", s=70, c=colour, edgecolors="black",
                        zorder=7)
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            if np.hypot(*(b - a)[:2]) > min_arrow:
                mid = (a + b) / 2
                top.annotate("", xy=mid[:2] + (b - a)[:2] * 0.01, xytext=mid[:2],
                             arrowprops=dict(arrowstyle="->", color=colour, lw=1.5))
        if view is not None and waypoints.shape[1] == 3:
            view.plot(waypoints[:, 0], waypoints[:, 1], waypoints[:, 2], color=colour, lw=2,
                      ls=style)


def _draw_points(top, view, scenario) -> None:
    """The inspection points (labelled by id when few) and the depot."""
    pts = scenario.positions
    labelled = len(pts) <= LABELLED_POINTS
    top.scatter(pts[:, 0], pts[:, 1], s=60 if labelled else 15, c="white", edgecolors="black",
                zorder=5)
    for pid, (x, y) in zip(scenario.ids, pts[:, :2]) if labelled else ():
        top.annotate(str(pid), (x, y), xytext=(5, 5), textcoords="offset points", fontsize=9,
                     zorder=6)
    centres = scenario.centres or [Centre("depot", scenario.depot)]
    for k, centre in enumerate(centres):
        marker = CENTRE_MARKERS[k % len(CENTRE_MARKERS)]
        top.scatter(*centre.position[:2], marker=marker, s=140, c="black", zorder=6,
                    label="depot" if not scenario.centres else f"centre {centre.id}")
        if view is not None:
            view.scatter(*centre.position, marker=marker, c="black", s=60)
    if view is not None:
        view.scatter(pts[:, 0], pts[:, 1], pts[:, 2], c="black", s=15)


def _box_3d(ax, lo, hi, colour):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    for z in (z0, z1):
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], z, color=colour, lw=0.8)
    for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        ax.plot([x, x], [y, y], [z0, z1], color=colour, lw=0.8)


def convergence(best: np.ndarray, mean: np.ndarray, path: str | Path, *, title: str = "",
                stages: int = 1) -> Path:
    """Best (linear scale) and mean (log scale: infeasible plans cost far more) penalised cost
    per generation.

    Args:
        best, mean: (G + 1,) one run, or (R, G + 1) several runs (median line, min-max band).
        stages: GA stages laid end to end along the generations (fleet descent), each
            marked where it starts.
    """
    fig = Figure(figsize=(8, 6.5))
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    gens = np.arange(np.shape(best)[-1])
    final = float(np.min(np.atleast_2d(best)[:, -1]))
    for ax, values, colour, name in ((top, best, "#1f77b4", "best"),
                                     (bottom, mean, "#ff7f0e", "mean")):
        values = np.atleast_2d(values)
        many = len(values) > 1
        ax.plot(gens, np.median(values, axis=0), color=colour, lw=2,
                label=f"{name}, median of {len(values)} runs" if many else name)
        if many:
            ax.fill_between(gens, values.min(axis=0), values.max(axis=0), color=colour,
                            alpha=0.2, label="min to max over runs")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    top.axhline(final, color="black", ls=":", lw=1)
    length = len(gens) // max(stages, 1)
    for k in range(1, stages):
        for ax in (top, bottom):
            ax.axvline(k * length, color="grey", ls="--", lw=0.8)
        top.annotate(f"descent stage {k}", (k * length, 0), xycoords=("data", "axes fraction"),
                     xytext=(3, 4), textcoords="offset points", fontsize=7, color="grey",
                     rotation=90)
    top.set(ylabel="best penalised cost (yuan)",
            title=title or f"convergence (final best {final:.2f} yuan)")
    bottom.set(yscale="log", xlabel="generation", ylabel="mean (yuan, log)")
    return _save(fig, path)


def schedule_chart(plan: Plan, path: str | Path) -> Path:
    """One row per UAV: flight, waiting and inspection as bars, and under them each point's
    tolerance window (light) and agreed window (dark); late or early starts in red."""
    fig = Figure(figsize=(13, 1.6 + 1.3 * max(plan.uavs, 1)))
    ax = fig.add_subplot()
    for k, route in enumerate(plan.routes):
        y = plan.uavs - 1 - k
        clock = route.depart
        for visit in route.schedule:
            ax.barh(y + 0.22, visit.arrival - clock, left=clock, height=0.3, color="#9ecae1")
            if visit.wait > 0:
                ax.barh(y + 0.22, visit.wait, left=visit.arrival, height=0.3, color="#fdd0a2",
                        hatch="..", edgecolor="#e6550d", lw=0)
            off = visit.early > 0 or visit.late > 0
            mark = "#d62728" if visit.late > 0 else "#7b3294"
            ax.barh(y + 0.22, visit.end - visit.start, left=visit.start, height=0.3,
                    color=mark if off else "#31a354")
            ax.text((visit.start + visit.end) / 2, y + 0.42, str(visit.point), ha="center",
                    va="bottom", fontsize=8)
            if off:
                ax.annotate(f"{visit.late:.0f} s late" if visit.late else f"{visit.early:.0f} s early",
                            (visit.start, y + 0.37), xytext=(0, 12), textcoords="offset points",
                            ha="center", fontsize=7, color=mark,
                            arrowprops=dict(arrowstyle="-", color=mark))
            clock = visit.end
        ax.barh(y + 0.22, route.return_ - clock, left=clock, height=0.3, color="#9ecae1")
        for m, visit in enumerate(route.schedule):
            lane = y - 0.05 - 0.09 * (m % 3)
            ax.plot(visit.tolerance, [lane, lane], color="#bdbdbd", lw=4, solid_capstyle="butt")
            ax.plot(visit.window, [lane, lane], color="#636363", lw=4, solid_capstyle="butt")
            ax.text(visit.tolerance[0] - 3, lane, str(visit.point), ha="right", va="center",
                    fontsize=6, color="#404040")
            ax.plot([visit.start], [lane], marker="|", color="#d62728" if (visit.late or visit.early)
                    else "black", ms=9)
    ax.set_yticks(range(plan.uavs), [f"UAV {plan.uavs - k}" for k in range(plan.uavs)])
    ax.set(xlabel="time (s)", title="schedule: flight (blue), waiting (orange), inspection "
           "(green; red when late, purple when early); windows below: agreed (dark), "
           "tolerance (light), start |")
    ax.title.set_fontsize(9)
    ax.set_ylim(-0.5, plan.uavs)
    ax.grid(True, axis="x", alpha=0.3)
    return _save(fig, path)



def sensitivity(sweep, name: str, path: str | Path) -> Path:
    """Cost, distance and UAVs against one swept parameter: each seed as a dot, the mean as a
    line, the min-max spread as a band (the paper's Figures 8-11)."""
    groups: dict[float, list[dict]] = {}
    for setting in sweep.settings():
        if name in setting["params"]:
            groups.setdefault(setting["params"][name], []).extend(setting["runs"])
    xs = sorted(groups)
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    for ax, key, label in zip(axes, ("cost", "distance", "uavs"),
                              ("cost (yuan)", "distance (m)", "UAVs")):
        values = [np.array([r[key] for r in groups[x]], dtype=float) for x in xs]
        for x, v in zip(xs, values):
            jitter = (np.arange(len(v)) - (len(v) - 1) / 2) * 0.004 * (max(xs) - min(xs) or 1)
            ax.scatter(x + jitter, v, s=14, alpha=0.6, color="#1f77b4",
                       label="runs" if x == xs[0] else None)
        ax.plot(xs, [v.mean() for v in values], color="#d62728", lw=2, marker="o", label="mean")
        ax.fill_between(xs, [v.min() for v in values], [v.max() for v in values],
                        color="#d62728", alpha=0.12, label="min to max")
        ax.set(xlabel=name, ylabel=label)
        ax.set_xticks(xs)
        ax.grid(True, alpha=0.3)
        if key == "uavs":
            ax.yaxis.get_major_locator().set_params(integer=True)
    axes[0].legend(fontsize=8)
    seeds = len(sweep.result.seeds)
    fig.suptitle(f"{sweep.result.scenario.name}: sensitivity to {name} ({seeds} seeds per value)")
    return _save(fig, path)


def variant_convergence(comparison, path: str | Path) -> Path:
    """Best penalised cost per generation of each variant: mean over seeds and min-max band."""
    fig = Figure(figsize=(8, 4.8))
    ax = fig.add_subplot()
    for k, (name, result) in enumerate(comparison.results.items()):
        best = result.best_history.reshape(-1, result.best_history.shape[-1])
        gens = np.arange(best.shape[1])
        colour = COLOURS[k % len(COLOURS)]
        ax.plot(gens, best.mean(axis=0), color=colour, lw=2,
                label=f"{name} (mean of {len(best)} runs)")
        ax.fill_between(gens, best.min(axis=0), best.max(axis=0), color=colour, alpha=0.15)
    ax.set(yscale="log", xlabel="generation", ylabel="best penalised cost (yuan, log)",
           title="convergence of the GA variants (band: min to max over seeds)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return _save(fig, path)
