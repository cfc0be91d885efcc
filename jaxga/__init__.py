"""jaxga: UAV safety-inspection routing with fuzzy time windows, solved by a batched JAX GA.

The pipeline: a :class:`Scenario` (TOML, validated on load) -> 3D grid A* distances
(:func:`flight_map`, cached on disk) -> route sets scored by the NumPy reference evaluator
(:func:`evaluate`), the oracle of every faster path -> the batched JAX GA (:func:`solve`).
"""

__version__ = "0.1.0"  # first: modules below record it in their outputs

import logging

from ._devices import request_host_devices

request_host_devices()  # before the first import of jax below

from . import stop as stop
from ._devices import enable_compilation_cache as enable_compilation_cache
from .distances import FlightMap as FlightMap
from .compare import Comparison as Comparison
from .compare import compare as compare
from .diagnose import check_scenario as check_scenario
from .distances import flight_map as flight_map
from .errors import JaxgaError as JaxgaError
from .errors import ParameterError as ParameterError
from .errors import RouteError as RouteError
from .errors import ScenarioError as ScenarioError
from .evaluate import evaluate as evaluate
from .generate import generate as generate
from .grid import Box as Box
from .grid import Cylinder as Cylinder
from .grid import Grid as Grid
from .params import Config as Config
from .params import GAParams as GAParams
from .params import Params as Params
from .params import params_from_scenario as params_from_scenario
from .overrides import with_overrides as with_overrides
from .plan import Plan as Plan
from .plan import Route as Route
from .plan import Violation as Violation
from .plan import Visit as Visit
from .progress import Progress as Progress
from .plan import read_routes as read_routes
from .plan import routes_from_plan as routes_from_plan
from .scenario import Scenario as Scenario
from .scenario_io import load_scenario as load_scenario
from .search.config import SearchConfig as SearchConfig
from .scenario_io import scenario_from_matrices as scenario_from_matrices
from .scenario_io import shipped_scenarios as shipped_scenarios
from .replan import Replanned as Replanned
from .replan import replan as replan
from .result import Result as Result
from .solomon import read_solomon as read_solomon
from .vrplib_io import read_vrplib as read_vrplib
from .solve import repeat as repeat
from .solve import solve as solve
from .sweep import Sweep as Sweep
from .sweep import sweep as sweep
from .versions import show_versions as show_versions


__all__ = [
    "Box",
    "Comparison",
    "Config",
    "Cylinder",
    "FlightMap",
    "GAParams",
    "Grid",
    "JaxgaError",
    "ParameterError",
    "Params",
    "Plan",
    "Progress",
    "Replanned",
    "Result",
    "Route",
    "RouteError",
    "Scenario",
    "ScenarioError",
    "SearchConfig",
    "Sweep",
    "Violation",
    "Visit",
    "check_scenario",
    "compare",
    "enable_compilation_cache",
    "evaluate",
    "flight_map",
    "generate",
    "load_scenario",
    "params_from_scenario",
    "read_routes",
    "read_solomon",
    "read_vrplib",
    "repeat",
    "replan",
    "scenario_from_matrices",
    "routes_from_plan",
    "shipped_scenarios",
    "show_versions",
    "solve",
    "stop",
    "sweep",
    "with_overrides",
]

logging.getLogger(__name__).addHandler(logging.NullHandler())
