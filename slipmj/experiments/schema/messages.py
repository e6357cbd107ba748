"""Pydantic's validation errors in slipmj's words: one ``(key path, reason)`` each.

A check that needs slipmj's own words raises :class:`Invalid` with the key it concerns
(relative to the value it checks); :func:`message` reads it back. Everything else is
pydantic's own error (its ``type``, ``loc`` and ``ctx``), reworded:
``expected a number, got str 'fast'``; an unknown key (``extra="forbid"``) lists the keys
its model knows (:func:`known_at`).
"""

from __future__ import annotations

import typing
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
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
    if isinstance(value, (dict, list, tuple)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return "nothing (null)" if value is None else f"{type(value).__name__} {value!r}"


def known_keys(mapping: Mapping, known: Iterable[str], prefix: str = "") -> None:
    """Refuses the first key of ``mapping`` that is not ``known``, listing those."""
    known = tuple(known)
    for key in mapping:
        if key not in known:
            raise Invalid(f"{prefix}{key}", f"unknown key (expected one of: {', '.join(known)})")


def plain_text(text: str, key: str, what: str) -> None:
    """Refuses a control character in ``text``: names and labels go into the run's CSV
    tables, one row a line, and a carriage return, a line separator or any C0/C1
    control would break a row (or a terminal's line)."""
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Zl", "Zp"):
            bad = f"U+{ord(ch):04X}"
            raise Invalid(key, f"expected {what} without control characters, got {bad} in {text!r}")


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
#: Tags of the tagged unions (a gain axis' forms, a vary entry's): in an error's location,
#: not the file's.
_TAGS = {"sweep": ("range", "values"), "vary": ("list", "mapping")}


def _file_loc(loc) -> tuple:
    """The location without the tag of a tagged union, which is not a key of the file."""
    if len(loc) >= 3 and loc[2] in _TAGS.get(loc[0], ()):
        return loc[:2] + loc[3:]
    return tuple(loc)


def _path(loc) -> str:
    """``("sweep", "kp", "range", "num")`` -> ``"sweep.kp.num"``; list indices as ``[i]``."""
    out = ""
    for part in _file_loc(loc):
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _models(annotation) -> dict:
    """Tag (or None) -> each pydantic model an annotation holds, through Annotated,
    Optional and unions."""
    found: dict = {}
    args, tag = typing.get_args(annotation), None
    if typing.get_origin(annotation) is typing.Annotated:
        tag = next((m.tag for m in annotation.__metadata__ if isinstance(m, Tag)), None)
        args = args[:1]
    elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return {None: annotation}
    for arg in args:
        for t, model in _models(arg).items():
            found[tag if tag is not None else t] = model
    return found


def known_at(model: type[BaseModel], loc) -> tuple[str, ...]:
    """The keys the model at ``loc`` (a pydantic error's location below ``model``, the
    unknown key last) knows, in order; () where the location leaves the models."""
    union: dict = {}
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if part in union:  # the tag of the union the previous key holds
            model, union = union[part], {}
            continue
        fields = {f.alias or n: f for n, f in model.model_fields.items()}
        union = _models(fields[part].annotation) if part in fields else {}
        if not union:
            return ()
        model = next(iter(union.values()))
    return tuple(f.alias or n for n, f in model.model_fields.items() if not f.exclude)


def message(error: Mapping[str, Any], model: type[BaseModel] | None = None) -> tuple[str, str]:
    """(key path, reason) of one pydantic error of ``model`` (which words an unknown key)."""
    kind, ctx, given = error["type"], error.get("ctx") or {}, error.get("input")
    key, cause = _path(error["loc"]), ctx.get("error")
    if isinstance(cause, UncertaintyError):  # every bad entry of the set, one line each
        return "", "\n".join(cause.lines)
    if isinstance(cause, Invalid):  # our own check: it names its key relative to loc
        if cause.key:
            sep = "" if cause.key.startswith("[") or not key else "."
            key = f"{key}{sep}{cause.key}"
        return key, cause.reason
    if kind == "missing":
        return key, "missing (required key)"
    if kind == "extra_forbidden":
        known = known_at(model, error["loc"]) if model is not None else ()
        return key, f"unknown key (expected one of: {', '.join(known)})"
    if kind in ("greater_than", "greater_than_equal"):
        bound = ctx.get("gt", ctx.get("ge"))
        what = "an integer" if isinstance(bound, int) else "a number"
        return key, f"expected {what} {'>' if 'gt' in ctx else '>='} {bound:g}, got {given!r}"
    if kind == "less_than_equal":
        return key, f"expected at most {ctx['le']:,}, got {given!r}"
    if kind in ("enum", "literal_error"):
        names = ctx["expected"].replace("'", "").replace(" or ", ", ")
        return key, f"expected one of {names}, got {show(given)}"
    if kind == "string_pattern_mismatch":  # the one pattern: models.NAME
        return key, f"expected letters, digits, '_', '-' or '.', got {given!r}"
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
    unknown = (
        e
        for e in errors
        if e["type"] == "extra_forbidden"
        or str((e.get("ctx") or {}).get("error")).startswith("unknown")
    )
    return next(unknown, errors[0])
