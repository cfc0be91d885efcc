"""Scenario documents as TOML text, with no dependency (the standard library reads TOML but
does not write it).

Scenario documents are plain: tables, arrays of tables, and key/value pairs whose values are
strings, booleans, integers, floats or (nested) arrays of those. :func:`to_toml` writes exactly
that subset, so that ``tomllib.loads(to_toml(document)) == document`` for every such document,
and a scenario written and loaded again (:func:`jaxga.load_scenario`) has the same fingerprint.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
# Characters a TOML basic string must escape (control characters, DEL, the quote, backslash).
SHORT_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
                 "\r": "\\r"}


def to_toml(document: Mapping[str, Any], *, comments: Sequence[str] = ()) -> str:
    """TOML text of a document.

    Key/value pairs come first in each table, then its sub-tables (``[grid]``) and arrays of
    tables (``[[points]]``), each after a blank line. A non-empty list whose items are all
    tables is written as an array of tables; every other list is an inline array.

    Args:
        document: a mapping of string keys to strings, booleans, integers, floats, lists of
            those, tables (mappings) and lists of tables.
        comments: lines written first, each as a ``# ...`` comment, then a blank line.

    Returns:
        The text, ending in a newline.

    Raises:
        TypeError: a value of another type (``None``, a set, a table inside an inline array).
        ValueError: a comment holds a line break or another control character.

    Examples:
        >>> print(to_toml({"name": "x", "grid": {"shape": [2, 2, 1]}, "points": [{"id": 1}]}))
        name = "x"
        <BLANKLINE>
        [grid]
        shape = [2, 2, 1]
        <BLANKLINE>
        [[points]]
        id = 1
        <BLANKLINE>
    """
    body = _table_lines(document, ())
    while body and not body[0]:
        body.pop(0)
    head = [_comment(c) for c in comments]
    if head:
        head.append("")
    return "\n".join(head + body) + "\n"


def _comment(text: str) -> str:
    """One comment line ``# text``."""
    if any(ord(ch) < 0x20 and ch != "\t" or ord(ch) == 0x7F for ch in text):
        raise ValueError(f"a TOML comment must be one line without control characters: {text!r}")
    return f"# {text}".rstrip()


def _is_table_array(value: Any) -> bool:
    return (isinstance(value, (list, tuple)) and bool(value)
            and all(isinstance(v, Mapping) for v in value))


def _table_lines(table: Mapping[str, Any], path: tuple[str, ...]) -> list[str]:
    """Lines of one table's key/value pairs, then of its sub-tables and arrays of tables."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in table.items()
             if not isinstance(v, Mapping) and not _is_table_array(v)]
    for k, v in table.items():
        inner = (*path, _key(k))
        if isinstance(v, Mapping):
            lines += ["", f"[{'.'.join(inner)}]", *_table_lines(v, inner)]
        elif _is_table_array(v):
            for item in v:
                lines += ["", f"[[{'.'.join(inner)}]]", *_table_lines(item, inner)]
    return lines


def _key(key: Any) -> str:
    """A key, bare when TOML allows it, else quoted."""
    if not isinstance(key, str):
        raise TypeError(f"TOML keys are strings (got {key!r})")
    return key if BARE_KEY.fullmatch(key) else _string(key)


def _value(value: Any) -> str:
    """An inline value: string, boolean, integer, float or array."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return int.__repr__(value)  # a subclass's own repr (an enum's, say) is not TOML
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        # The shortest text that reads back to the same float, valid TOML; float's own repr,
        # as NumPy's float64 writes itself as np.float64(...).
        return float.__repr__(value)
    if isinstance(value, str):
        return _string(str(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__} value {value!r}")


def _string(text: str) -> str:
    """A TOML basic string, with the characters it may not hold escaped."""
    out = []
    for ch in text:
        if ch in SHORT_ESCAPES:
            out.append(SHORT_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
