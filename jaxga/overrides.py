"""Named parameter overrides: the knobs a sweep varies, by the names of docs/cli.md.

:func:`with_overrides` applies ``{"speed": 1.5, "penalty_scale": 2.0}`` to a
:class:`~jaxga.params.Params`; with several UAV types, ``NAME@TYPE`` sets one type's number
(docs/scenarios.md). :func:`check_value` is the range check every value passes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .errors import ParameterError
from .params import Params

# name -> (fields it sets, whether the value multiplies them, smallest allowed value, strict)
_OVERRIDES: dict[str, tuple[tuple[str, ...], bool, float, bool]] = {
    "speed": (("speed",), False, 0.0, True),
    "fleet": (("fleet",), False, 1.0, False),
    "fixed": (("fixed",), False, 0.0, False),
    "flight_per_m": (("flight_per_m",), False, 0.0, False),
    "hover_per_s": (("hover_per_s",), False, 0.0, False),
    "early_per_s": (("early_per_s",), False, 0.0, False),
    "late_per_s": (("late_per_s",), False, 0.0, False),
    "cruise_limit": (("cruise_limit",), False, 0.0, True),
    "hover_limit": (("hover_limit",), False, 0.0, True),
    "service": (("service",), False, 0.0, False),
    "capacity": (("capacity",), False, 0.0, True),
    "energy_scale": (("flight_per_m", "hover_per_s"), True, 0.0, False),
    "penalty_scale": (("early_per_s", "late_per_s"), True, 0.0, False),
}
OVERRIDE_NAMES = tuple(_OVERRIDES)


def with_overrides(params: Params, overrides: Mapping[str, float],
                   types: Sequence[str] = ()) -> Params:
    """Parameters with named overrides applied (the names of docs/cli.md).

    ``energy_scale`` multiplies C_d and C_h, ``penalty_scale`` theta1 and theta2 (0.5 is
    -50 %); ``service`` sets every point's inspection time; the other names set their field.
    With several UAV types (``params.vehicles``; ``types`` their names), ``NAME@TYPE`` sets
    NAME for that type alone (:data:`TYPE_OVERRIDES`), and NAME alone is refused for them.

    Raises:
        ParameterError: an unknown name or type, a name the types set each for itself, or
            a value that is not a finite number in range.

    Examples:
        >>> from jaxga import load_scenario, params_from_scenario
        >>> p = with_overrides(params_from_scenario(load_scenario("factory20-open")),
        ...                    {"speed": 1.5, "penalty_scale": 2.0})
        >>> float(p.speed), float(p.late_per_s)
        (1.5, 33.4)
    """
    changes: dict[str, np.ndarray] = {}
    per_type: dict[str, np.ndarray] = {}
    for name, value in overrides.items():
        base, at, kind = override_name(name)
        fields, scales, minimum, strict = _OVERRIDES[base]
        value = check_value(name, value, minimum, strict)
        if at or (params.vehicles is not None and base in ("fleet", *TYPE_OVERRIDES)):
            one_type = params.vehicles is not None and params.vehicles.speed.shape[-1] == 1
            # (one type at several centres: the name alone is that type's)
            row = 0 if one_type and not at and base != "fleet" else _type_index(
                params, name, base, kind, types)
            for field in fields:
                current = per_type.get(field, np.asarray(getattr(params.vehicles, field),
                                                         dtype=np.float64))
                per_type[field] = current.copy()
                per_type[field][row] = current[row] * value if scales else value
                if row == 0:  # the scalars hold the first type's numbers
                    changes[field] = np.asarray(per_type[field][0])
            continue
        if name == "fleet" and value != int(value):
            raise ParameterError(f"parameter 'fleet': expected a whole number of UAVs (got {value!r})")
        for field in fields:
            current = changes.get(field, np.asarray(getattr(params, field), dtype=np.float64))
            changes[field] = current * value if scales else np.full_like(current, value)
    if per_type:
        changes["vehicles"] = params.vehicles.replace(**per_type)
    return params.replace(**changes)


TYPE_OVERRIDES = ("speed", "cruise_limit", "hover_limit", "capacity", "fixed", "flight_per_m",
                  "hover_per_s", "energy_scale")
"""The override names a UAV type sets for itself, as ``NAME@TYPE``."""


def override_name(name: str) -> tuple[str, str, str]:
    """``(NAME, "@", TYPE)`` of an override name (``("speed", "", "")`` for ``speed``).

    Raises:
        ParameterError: NAME is not an override name.
    """
    base, at, kind = name.partition("@")
    if base not in _OVERRIDES:
        raise ParameterError(
            f"unknown parameter {name!r} (known: {', '.join(OVERRIDE_NAMES)}; with several "
            f"UAV types, {', '.join(TYPE_OVERRIDES)} as NAME@TYPE)")
    return base, at, kind


def _type_index(params: Params, name: str, base: str, kind: str, types: Sequence[str]) -> int:
    """The index of the UAV type an override ``name`` (``base@kind``) names.

    Raises:
        ParameterError: no types, a name they do not set, the fleet, or an unknown type.
    """
    if params.vehicles is None:
        raise ParameterError(f"parameter {name!r}: NAME@TYPE names a UAV type, and the "
                             "scenario has one type (give the name alone)")
    if base == "fleet":
        raise ParameterError(f"parameter {name!r}: the UAV types' counts at the centres set "
                             "the fleet; change them in [[fleet.types]]")
    if base not in TYPE_OVERRIDES:
        raise ParameterError(f"parameter {name!r}: {base} is the same for every UAV type "
                             "(give the name alone)")
    if not kind:
        raise ParameterError(f"parameter {name!r}: the scenario's UAV types "
                             f"({', '.join(types)}) set it each for itself; name one, "
                             f"as {base}@{types[0] if types else 'TYPE'}")
    if not types:
        raise ParameterError(f"parameter {name!r}: give the scenario's UAV type names "
                             "(with_overrides(params, overrides, scenario.type_names))")
    if kind not in types:
        raise ParameterError(f"parameter {name!r}: no UAV type {kind!r} (types: "
                             f"{', '.join(types)})")
    return list(types).index(kind)


# Largest parameter value accepted: the GA computes in float32 (about 3.4e38 at most), and a
# penalised cost multiplies values such as costs, seconds and counts together.
MAGNITUDE_LIMIT = 1e15
# Largest violation weight (yuan) a run may have, keeping penalised costs finite in float32.
WEIGHT_LIMIT = 1e30


def check_value(name: str, value: object, minimum: float, strict: bool) -> float:
    """``value`` as a float, or a :class:`ParameterError` naming ``name`` and the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ParameterError(f"parameter {name!r}: expected a number (got {value!r})")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"parameter {name!r}: expected a finite number (got {value!r})")
    if value < minimum or (strict and value == minimum):
        bound = "above" if strict else "at least"
        raise ParameterError(f"parameter {name!r}: must be {bound} {minimum:g} (got {value!r})")
    if abs(value) > MAGNITUDE_LIMIT:
        raise ParameterError(f"parameter {name!r}: {value!r} is beyond the float32 engine's safe "
                             f"range (at most {MAGNITUDE_LIMIT:g} in size)")
    return value
