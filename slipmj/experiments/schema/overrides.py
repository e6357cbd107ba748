"""Reading an experiment file: YAML, ``--set KEY=VALUE`` overrides, validation.

``--set`` overrides (:func:`apply_overrides`) act on the raw mapping before validation,
so they are checked exactly like the file. Every problem raises
:class:`~slipmj.errors.ConfigError`, one line: ``FILE: KEY.PATH: what was expected``.

The YAML is read by :class:`slipmj.safe_input.BoundedLoader` (regular files only, a size
cap, an alias budget, a depth limit, no duplicate keys, 64-bit integers, and YAML 1.2's
floats, so ``noise_psd: 1e-5`` means the number).
"""

from __future__ import annotations

import copy
from typing import Any

import yaml
from pydantic import ValidationError

from slipmj.errors import ConfigError
from slipmj.experiments.schema.messages import first, message, show
from slipmj.experiments.schema.models import Experiment
from slipmj.safe_input import BoundedLoader, Refused, read_yaml_file


def from_mapping(raw, source: str = "<string>", *, overridden=()) -> Experiment:
    """Validates the parsed YAML ``raw`` (a dict) into an :class:`Experiment`;
    ``overridden``: the keys ``--set`` gave (a message about one says so)."""
    if raw is None:
        raise ConfigError(
            source, "", "the file is empty (expected a mapping with name, controller, sweep)"
        )
    if not isinstance(raw, dict):
        raise ConfigError(source, "", f"expected a mapping at the top, got {show(raw)}")
    try:
        return Experiment.model_validate(raw).replace(source=str(source))
    except ValidationError as err:
        key, reason = message(first(err.errors(include_url=False)), Experiment)
        if not key and "\n" in reason:  # every bad entry, each naming the file, in one line
            reason = reason.replace("\n", f"; {source}: ")
        if any(key == o or key.startswith((o + ".", o + "[")) for o in overridden):
            reason += " (set with --set)"
        raise ConfigError(source, key, reason) from None


def parse_override(text: str, source: str = "--set") -> tuple[str, Any]:
    """``"sweep.kp.num=5"`` -> ``("sweep.kp.num", 5)``; the value is read as YAML."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(source, "--set", f"expected KEY=VALUE, got {text!r}")
    try:
        parsed = yaml.load(value, Loader=BoundedLoader)  # noqa: S506 - a SafeLoader subclass
    except Refused as err:
        raise ConfigError(source, key, f"--set: {err.reason}") from None
    except yaml.YAMLError:
        parsed = value
    return key, parsed


def apply_overrides(raw: dict, overrides, source: str = "<string>") -> dict:
    """Sets each ``(dotted.key, value)`` in a copy of ``raw``.

    ``vary.plant.v0=[1, 2]`` replaces the variation (a file has at most one);
    ``vary=null`` removes it. Other paths create mappings as needed.
    """
    raw = copy.deepcopy(raw) if isinstance(raw, dict) else {}
    for key, value in overrides:
        parts = key.split(".")
        if parts[0] == "vary" and len(parts) > 1:
            vkey = ".".join(parts[1:])
            current = raw.get("vary") or {}
            head = next((k for k in current if vkey == k or vkey.startswith(k + ".")), None)
            if head is not None and head != vkey:  # vary.plant.v0.labels=[...]
                spec = current[head]
                if not isinstance(spec, dict):
                    spec = {"values": spec}
                spec[vkey[len(head) + 1 :]] = value
                raw["vary"] = {head: spec}
            else:
                raw["vary"] = {vkey: value}
            continue
        if parts[0] == "uncertainty" and len(parts) > 2 and parts[1] == "plant":
            parts = [parts[0], f"plant.{parts[2]}", *parts[3:]]  # its keys hold a dot
        node = raw
        for i, part in enumerate(parts[:-1]):
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            if not isinstance(nxt, dict):
                raise ConfigError(
                    source,
                    ".".join(parts[: i + 1]),
                    f"--set {key}: expected a mapping here, got {show(nxt)}",
                )
            node = nxt
        node[parts[-1]] = value
    return raw


def load(path, overrides=()) -> Experiment:
    """Reads, overrides and validates an experiment file.

    Args:
      path: the YAML file.
      overrides: ``["KEY=VALUE", ...]`` strings or ``(key, value)`` pairs.
    """
    source = str(path)
    raw = read_yaml_file(path, BoundedLoader)  # regular files only, bounded (slipmj.safe_input)
    pairs = [parse_override(o, source) if isinstance(o, str) else tuple(o) for o in overrides]
    if pairs:
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(source, "", f"expected a mapping at the top, got {show(raw)}")
        raw = apply_overrides(raw or {}, pairs, source)
    return from_mapping(raw, source, overridden=[k for k, _ in pairs])
