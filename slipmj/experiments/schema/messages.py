"""Pydantic's validation errors in slipmj's words: one ``(key path, reason)`` each.

A validator that needs slipmj's own words raises :class:`Invalid` with the key it
concerns (relative to the value it checks); :func:`message` reads it back. Everything
else is pydantic's own error, reworded: ``expected a number, got str 'fast'``.
"""

from __future__ import annotations

import typing
from collections.abc import Mapping, Sequence
from typing import Any

from pydantic import BaseModel, Tag

from slipmj.experiments.uncertainty import UncertaintyError


class Invalid(ValueError):
    """Raised inside a validator: ``key`` (relative to the value checked) and ``reason``."""

    def __init__(self, key: str, reason: str):
        super().__init__(reason)
        self.key, self.reason = key, reason


def show(value) -> str:
    """How a message names a value the user gave."""
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return "nothing (null)" if value is None else f"{type(value).__name__} {value!r}"


_WHAT = {
    "float_type": "a number",
    "int_type": "an integer",
    "string_type": "a string",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "tuple_type": "a list",
    "bool_type": "true or false",
    "finite_number": "a finite number",
    "int_from_float": "an integer",
}
#: Tags of the gain axis' tagged union: in an error's location, not the file's.
_TAGS = ("range", "values")


def _path(loc) -> str:
    """``("sweep", "kp", "range", "num")`` -> ``"sweep.kp.num"``; list indices as ``[i]``."""
    if len(loc) >= 3 and loc[0] == "sweep" and loc[2] in _TAGS:
        loc = loc[:2] + loc[3:]  # the tag of the gain-axis union is not a key of the file
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _models(hint, tag=None) -> list[tuple[str | None, type[BaseModel]]]:
    """The pydantic models a field's type hint holds (through Annotated, unions, tuples),
    each with the tag that names it in a tagged union."""
    if isinstance(hint, type) and issubclass(hint, BaseModel):
        return [(tag, hint)]
    if typing.get_origin(hint) is typing.Annotated:
        tags = [m.tag for m in hint.__metadata__ if isinstance(m, Tag)]
        return _models(typing.get_args(hint)[0], tags[0] if tags else tag)
    return [m for arg in typing.get_args(hint) for m in _models(arg)]


def known_keys(root: type[BaseModel], loc) -> list[str]:
    """The keys of the mapping at ``loc[:-1]`` (the location of an unknown key ``loc[-1]``)
    in a file validated by ``root``: the fields of the model found there."""
    models: list[tuple[str | None, type[BaseModel]]] = [(None, root)]
    for part in loc[:-1]:
        tagged = [(t, m) for t, m in models if t == part]
        if tagged:  # a tagged union's member: its tag is in loc, not in the file
            models = tagged
        elif not isinstance(part, int):  # (an int: a list item, of the same type)
            models = [
                found
                for _, m in models
                if part in m.model_fields
                for found in _models(m.model_fields[part].annotation)
            ]
    return [k for k, f in models[0][1].model_fields.items() if not f.exclude] if models else []


def message(error: Mapping[str, Any], root: type[BaseModel]) -> tuple[str, str]:
    """(key path, reason) of one pydantic error of a file validated by ``root``."""
    kind, ctx, given = error["type"], error.get("ctx") or {}, error.get("input")
    key, cause = _path(error["loc"]), ctx.get("error")
    if isinstance(cause, UncertaintyError):  # every bad entry of the set, one line each
        return "", "\n".join(cause.lines)
    if isinstance(cause, Invalid):  # our own check: it names its key relative to loc
        if cause.key:
            key = (
                f"{key}{cause.key}"
                if cause.key.startswith("[") or not key
                else f"{key}.{cause.key}"
            )
        return key, cause.reason
    if kind == "extra_forbidden":
        return key, f"unknown key (expected one of: {', '.join(known_keys(root, error['loc']))})"
    if kind == "missing":
        return key, "missing (required key)"
    if kind in ("greater_than", "greater_than_equal"):
        bound = ctx.get("gt", ctx.get("ge"))
        what = "an integer" if isinstance(bound, int) else "a number"
        return key, f"expected {what} {'>' if 'gt' in ctx else '>='} {bound:g}, got {given!r}"
    if kind == "less_than_equal":
        return key, f"expected at most {ctx['le']:,}, got {given!r}"
    if kind == "enum":
        names = ctx["expected"].replace("'", "").replace(" or ", ", ")
        return key, f"expected one of {names}, got {show(given)}"
    if kind == "too_short":
        return key, f"expected a non-empty list, got {show(given)}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return key, (
            "expected {start, stop, num}, {values: [...]} or a list of numbers, "
            f"got {show(given)}"
        )
    if kind in _WHAT:
        return key, f"expected {_WHAT[kind]}, got {show(given)}"
    return key, error["msg"]


def first(errors: Sequence[Mapping[str, Any]]) -> Mapping[str, Any]:
    """The error to report: an unknown key first (a misspelt key also makes its right
    spelling "missing"; the unknown key says what happened)."""
    return next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
