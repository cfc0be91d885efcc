"""A plan exported for flight software: waypoint CSV, GeoJSON and QGroundControl missions.

Every format follows each UAV along its A* path (docs/model.md): the legs between its depot
and points, cell centre to cell centre, with the times of the plan's schedule (a leg is flown
at constant speed from the previous inspection's end, or the take-off, to the arrival). See
docs/export.md for the columns, the features and the mission items.

Local coordinates are metres: x east, y north, z up from the grid's corner. GeoJSON (RFC
7946) and QGroundControl need the site's ``origin`` (latitude and longitude in degrees of
that corner, and its altitude in metres); positions are converted on the plane tangent to
the WGS84 ellipsoid at the origin, with its meridian and prime-vertical radii of curvature
there, which keeps the error within millimetres over a factory's few hundred metres.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .distances import FlightMap
from .errors import JaxgaError
from .grid import Box
from .output import write_csv, write_json
from .plan import Plan, Route, Visit
from .scenario import Scenario

FORMATS = ("csv", "geojson", "qgc")
WGS84_A = 6378137.0  # semi-major axis, metres
WGS84_E2 = 6.69437999014e-3  # first eccentricity squared
CIRCLE_SIDES = 32  # a cylinder's footprint in GeoJSON
UAV_TYPE = "default"  # the one UAV type of a scenario's fleet

# MAVLink commands and frames of a QGroundControl mission (mavlink common.xml).
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_TYPE_QUADROTOR = 2
MAV_AUTOPILOT_PX4 = 12


@dataclasses.dataclass(frozen=True)
class Origin:
    """Where the grid's corner (x = y = z = 0) lies: degrees north and east, metres above
    mean sea level."""

    lat: float
    lon: float
    alt: float

    @classmethod
    def parse(cls, text: str) -> Origin:
        """``"LAT,LON,ALT"`` (degrees, degrees, metres), e.g. ``"31.2304,121.4737,4"``."""
        parts = text.split(",")
        try:
            lat, lon, alt = (float(p) for p in parts)
        except ValueError:
            raise JaxgaError(f"--origin: expected LAT,LON,ALT in degrees and metres, e.g. "
                             f"31.2304,121.4737,4 (got {text!r})") from None
        if not (-90 < lat < 90 and -180 <= lon <= 180 and all(map(math.isfinite, (lat, lon, alt)))):
            raise JaxgaError(f"--origin: latitude must lie in (-90, 90) and longitude in "
                             f"[-180, 180] (got {text!r})")
        return cls(lat, lon, alt)

    def radii(self) -> tuple[float, float]:
        """Metres per radian of latitude (the meridian radius M) and of longitude (N cos lat,
        N the prime-vertical radius) at the origin."""
        s = math.sin(math.radians(self.lat))
        w = 1.0 - WGS84_E2 * s * s
        meridian = WGS84_A * (1.0 - WGS84_E2) / w**1.5
        return meridian, WGS84_A / math.sqrt(w) * math.cos(math.radians(self.lat))

    def geodetic(self, xyz: np.ndarray) -> np.ndarray:
        """(k, 3) local metres (x east, y north, z up; (k, 2) means z = 0) as (k, 3) longitude,
        latitude (degrees) and altitude (metres, the origin's plus z)."""
        xyz = np.atleast_2d(np.asarray(xyz, dtype=np.float64))
        if xyz.shape[1] == 2:
            xyz = np.concatenate([xyz, np.zeros((len(xyz), 1))], axis=1)
        north, east = self.radii()
        lat = self.lat + np.degrees(xyz[:, 1] / north)
        lon = self.lon + np.degrees(xyz[:, 0] / east)
        return np.stack([lon, lat, self.alt + xyz[:, 2]], axis=1)


@dataclasses.dataclass(frozen=True)
class Leg:
    """One flight between two stops of a route: its waypoints (k, 3) metres and times (k,)
    seconds, and the point id it ends at (0: the depot)."""

    waypoints: np.ndarray
    times: np.ndarray
    to: int


def visits_of(route: Route) -> dict[int, Visit]:
    """A route's visits by point id."""
    return {v.point: v for v in route.schedule}


def legs(plan: Plan, route: int, scenario: Scenario, fm: FlightMap) -> list[Leg]:
    """The legs of route ``route`` (0-based) of ``plan``, each timed from its departure (the
    take-off, or the end of the inspection before) to its arrival (the next arrival, or the
    landing), at constant speed along its waypoints."""
    r = plan.routes[route]
    index = {int(pid): k + 1 for k, pid in enumerate(scenario.ids)}
    rows = ([origin_row(scenario, r)] + [index[p] for p in r.points[1:-1]]
            + [centre_row(scenario, r)])
    visits = visits_of(r)
    out = []
    for (a, b), (i, j) in zip(zip(r.points[:-1], r.points[1:]), zip(rows[:-1], rows[1:])):
        waypoints = fm.path(i, j)
        if len(waypoints) == 0:
            raise JaxgaError(f"scenario {scenario.name}: its nodes have no positions, so a "
                             "plan of it cannot be exported")
        if waypoints.shape[1] == 2:  # a flat scenario without a grid flies at z = 0
            waypoints = np.concatenate([waypoints, np.zeros((len(waypoints), 1))], axis=1)
        leaves = r.depart if a == 0 else visits[a].end
        arrives = r.return_ if b == 0 else visits[b].arrival
        run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0),
                                                               axis=1))])
        share = run / run[-1] if run[-1] > 0 else np.zeros_like(run)
        out.append(Leg(waypoints, leaves + share * (arrives - leaves), int(b)))
    return out


def centre_row(scenario: Scenario, route: Route) -> int:
    """The matrix row of the centre ``route`` flies from (row 0 for a scenario that names no
    centres)."""
    if route.centre is None:
        return 0
    return scenario.centre_node(scenario.centre_ids.index(route.centre))


def origin_row(scenario: Scenario, route: Route) -> int:
    """The matrix row ``route`` begins at: where its UAV was, for a UAV in flight when the
    plan began (``route.uav``), else its centre's."""
    if route.uav is None:
        return centre_row(scenario, route)
    return scenario.flight_node([u.label for u in scenario.in_flight].index(route.uav))


def _vehicle(route: Route, scenario: Scenario) -> dict:
    """A route's ``type`` and ``depot`` as the formats write them: the names the scenario
    gives (``[[fleet.types]]``, ``[[depots]]``), else ``default`` and 0."""
    return {"type": route.uav_type or UAV_TYPE,
            "depot": route.centre if scenario.centres else 0}


def flight_rows(plan: Plan, scenario: Scenario, fm: FlightMap) -> list[dict]:
    """One row per waypoint of each UAV's path, in order: ``uav`` (1-based), ``type``,
    ``depot``, ``x``, ``y``, ``z`` (metres), ``t`` (seconds), ``event`` (takeoff, or resume
    for a UAV in flight when the plan began; pass, arrive, inspect_start, inspect_end, land)
    and ``point`` (the point id of an arrival or inspection, else empty)."""
    rows = []
    for u, r in enumerate(plan.routes):
        visits = visits_of(r)

        def row(xyz, t, event, point="", u=u):
            return {"uav": u + 1, **_vehicle(plan.routes[u], scenario),
                    "x": round(float(xyz[0]), 6),
                    "y": round(float(xyz[1]), 6), "z": round(float(xyz[2]), 6),
                    "t": round(float(t), 6), "event": event, "point": point}

        for k, leg in enumerate(legs(plan, u, scenario, fm)):
            if k == 0:
                rows.append(row(leg.waypoints[0], leg.times[0],
                                "takeoff" if r.uav is None else "resume"))
            rows += [row(w, t, "pass") for w, t in zip(leg.waypoints[1:-1], leg.times[1:-1])]
            end = leg.waypoints[-1]
            if leg.to == 0:
                rows.append(row(end, leg.times[-1], "land"))
                continue
            visit = visits[leg.to]
            rows += [row(end, visit.arrival, "arrive", leg.to),
                     row(end, visit.start, "inspect_start", leg.to),
                     row(end, visit.end, "inspect_end", leg.to)]
    return rows


def _footprint(obstacle) -> list[tuple[float, float]]:
    """An obstacle's footprint as a closed counter-clockwise ring of (x, y) metres."""
    if isinstance(obstacle, Box):
        (x0, y0, _), (x1, y1, _) = obstacle.min, obstacle.max
        ring = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    else:
        cx, cy = obstacle.center
        angles = np.linspace(0.0, 2 * math.pi, CIRCLE_SIDES, endpoint=False)
        ring = [(cx + obstacle.radius * math.cos(a), cy + obstacle.radius * math.sin(a))
                for a in angles]
    return ring + ring[:1]


def _heights(obstacle) -> tuple[float, float]:
    """An obstacle's lowest and highest z, metres."""
    return ((obstacle.min[2], obstacle.max[2]) if isinstance(obstacle, Box)
            else tuple(obstacle.z))


def _full_height(obstacle, grid) -> bool:
    """Whether an obstacle spans every height a UAV may fly at (a geofence has no height
    range, so a zone that can be flown over or under is no fence)."""
    low, high = _heights(obstacle)
    top = grid.extent[2] if grid.max_altitude is None else min(grid.extent[2], grid.max_altitude)
    return low <= 0.0 and high >= top


def _lon_lat(origin: Origin, xy: Sequence[tuple[float, float]]) -> list[list[float]]:
    ground = np.array([[x, y, 0.0] for x, y in xy])
    return [[round(lon, 9), round(lat, 9)] for lon, lat, _ in origin.geodetic(ground)]


def _position(origin: Origin, xyz) -> list[float]:
    lon, lat, alt = origin.geodetic(xyz)[0]
    return [round(float(lon), 9), round(float(lat), 9), round(float(alt), 4)]


def geojson(plan: Plan, scenario: Scenario, fm: FlightMap, origin: Origin) -> dict:
    """The plan as a GeoJSON FeatureCollection (RFC 7946): per route a LineString of its
    path; per inspection a Point with its times and penalty; the depot as a Point; each
    obstacle and no-fly zone as the Polygon of its footprint with its height range.
    Coordinates are longitude, latitude (degrees) and altitude above mean sea level (m)."""
    features = []

    def feature(geometry, **properties):
        features.append({"type": "Feature", "geometry": geometry, "properties": properties})

    for u, r in enumerate(plan.routes):
        route_legs = legs(plan, u, scenario, fm)
        path = np.vstack([route_legs[0].waypoints] + [g.waypoints[1:] for g in route_legs[1:]])
        feature({"type": "LineString", "coordinates": [_position(origin, w) for w in path]},
                kind="route", uav=u + 1, **_vehicle(r, scenario), distance_m=r.distance,
                depart_s=r.depart, return_s=r.return_, battery=r.battery)
        visits = visits_of(r)
        for leg in route_legs:
            if leg.to:
                v = visits[leg.to]
                feature({"type": "Point", "coordinates": _position(origin, leg.waypoints[-1])},
                        kind="inspection", uav=u + 1, point=v.point, arrival_s=v.arrival,
                        start_s=v.start, end_s=v.end, wait_s=v.wait, early_s=v.early,
                        late_s=v.late, penalty=v.penalty)
    for k, centre in enumerate(scenario.centre_ids):
        row = scenario.centre_node(k)
        feature({"type": "Point", "coordinates": _position(origin, fm.path(row, row)[0])},
                kind="depot", depot=centre if scenario.centres else 0)
    for obstacle in (scenario.grid.obstacles if scenario.grid is not None else ()):
        low, high = _heights(obstacle)
        feature({"type": "Polygon", "coordinates": [_lon_lat(origin, _footprint(obstacle))]},
                kind=obstacle.kind, z_min_m=low, z_max_m=high)
    return {"type": "FeatureCollection", "features": features}


def _item(command: int, params: Sequence[float | None], frame: int, jump: int) -> dict:
    """A QGroundControl mission item: MAVLink ``command`` with its 7 ``params`` (latitude,
    longitude and altitude last), in ``frame``, numbered ``jump`` (from 1)."""
    return {"type": "SimpleItem", "autoContinue": True, "command": command, "doJumpId": jump,
            "frame": frame, "params": [float(p) if p is not None else None for p in params],
            "AMSLAltAboveTerrain": None, "Altitude": params[6], "AltitudeMode": 1}


def qgc_plans(plan: Plan, scenario: Scenario, fm: FlightMap, origin: Origin) -> list[dict]:
    """One QGroundControl ``.plan`` document per UAV: take-off, the path's waypoints, at each
    point a waypoint that holds for the wait (when there is one) and a loiter for the
    inspection's length, the path home and a return to launch; the no-fly zones that span
    every flyable height as geofence exclusion polygons (cylinders as circles); a UAV in
    flight when the plan began starts with a waypoint where it is instead of the take-off.
    Home is the ground under the depot, and altitudes are metres above it
    (``MAV_FRAME_GLOBAL_RELATIVE_ALT``), those of the path: the take-off climbs to the depot
    cell's centre, where the path starts."""
    fence = {"version": 2, "polygons": [], "circles": []}
    for obstacle in (scenario.grid.obstacles if scenario.grid is not None else ()):
        if obstacle.kind != "no_fly" or not _full_height(obstacle, scenario.grid):
            continue
        if isinstance(obstacle, Box):
            ring = [[lat, lon] for lon, lat in _lon_lat(origin, _footprint(obstacle)[:-1])]
            fence["polygons"].append({"inclusion": False, "polygon": ring, "version": 1})
        else:
            (lon, lat), = _lon_lat(origin, [obstacle.center])
            fence["circles"].append({"circle": {"center": [lat, lon],
                                                "radius": obstacle.radius},
                                     "inclusion": False, "version": 1})
    plans = []
    for u, r in enumerate(plan.routes):
        route_legs = legs(plan, u, scenario, fm)
        home = route_legs[-1].waypoints[-1]  # its centre (where a UAV in flight lands)
        speed = r.distance / r.flight_s if r.flight_s > 0 else float(scenario.fleet.speed)
        items = []

        def add(command, xyz, p1=0.0, frame=MAV_FRAME_GLOBAL_RELATIVE_ALT):
            lon, lat, _ = origin.geodetic(xyz)[0]
            items.append(_item(command, [p1, 0.0, 0.0, None, round(float(lat), 9),
                                         round(float(lon), 9), round(float(xyz[2]), 4)],
                               frame, len(items) + 1))

        # a UAV in flight when the plan began flies on from where it is: no take-off
        add(MAV_CMD_NAV_TAKEOFF if r.uav is None else MAV_CMD_NAV_WAYPOINT,
            route_legs[0].waypoints[0])
        for leg in route_legs:
            for w in leg.waypoints[1:-1]:
                add(MAV_CMD_NAV_WAYPOINT, w)
            if leg.to == 0:
                add(MAV_CMD_NAV_WAYPOINT, leg.waypoints[-1])
                continue
            v = visits_of(r)[leg.to]
            if v.wait > 0:
                add(MAV_CMD_NAV_WAYPOINT, leg.waypoints[-1], p1=round(v.wait, 3))
            add(MAV_CMD_NAV_LOITER_TIME, leg.waypoints[-1], p1=round(v.end - v.start, 3))
        items.append(_item(MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0] * 7, MAV_FRAME_MISSION,
                           len(items) + 1))
        lon, lat, alt = origin.geodetic([home[0], home[1], 0.0])[0]
        plans.append({
            "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
            "mission": {"version": 2, "firmwareType": MAV_AUTOPILOT_PX4,
                        "vehicleType": MAV_TYPE_QUADROTOR, "cruiseSpeed": speed,
                        "hoverSpeed": speed, "globalPlanAltitudeMode": 1,
                        "plannedHomePosition": [round(float(lat), 9), round(float(lon), 9),
                                                round(float(alt), 4)],
                        "items": items},
            "geoFence": fence,
            "rallyPoints": {"version": 2, "points": []},
        })
    return plans


def export(plan: Plan, scenario: Scenario, fm: FlightMap, fmt: str, out: str | Path,
           origin: Origin | None = None) -> list[Path]:
    """Write ``plan`` in format ``fmt`` (:data:`FORMATS`) into the folder ``out``:
    ``waypoints.csv``, ``plan.geojson``, or ``uav-1.plan``, ``uav-2.plan``, ...; returns the
    paths written. ``origin`` is needed by ``geojson`` and ``qgc``."""
    if fmt not in FORMATS:
        raise JaxgaError(f"--format: one of {', '.join(FORMATS)} (got {fmt!r})")
    if fmt != "csv" and origin is None:
        raise JaxgaError(f"--origin: the {fmt} format places the plan on the globe and needs "
                         "the grid corner's LAT,LON,ALT (degrees, degrees, metres above sea)")
    out = Path(out)
    if fmt == "csv":
        return [write_csv(out / "waypoints.csv", flight_rows(plan, scenario, fm))]
    if fmt == "geojson":
        return [write_json(out / "plan.geojson", geojson(plan, scenario, fm, origin))]
    return [write_json(out / f"uav-{u + 1}.plan", doc)
            for u, doc in enumerate(qgc_plans(plan, scenario, fm, origin))]
