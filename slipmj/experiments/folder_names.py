"""Which run folder a run writes by default, and the check that keeps two runs of
different settings out of one folder.

``slipmj run FILE`` writes ``runs/<name>_<backend>``. With ``--set`` overrides that change
the experiment (beyond its backend, which the name already says) it writes
``runs/<name>_<backend>_<variant>``, the variant a short readable form of the overrides::

    --set sweep.method=search        -> runs/fig08_mpi_pareto_1d_method-search
    --set plant.lag_start=command    -> runs/fig11_mpi_actuator_lag_1d_lag_start-command
    --set sweep.kp.num=10            -> runs/fig08_mpi_pareto_1d_kp.num-10

so the grid run's tables and figures are never replaced by a search's or another lag
start's. A folder the user names (``--out``) is theirs: a run writes it whatever ran there.
A default folder that holds a finished run of other settings (the file was edited since,
or the run came from another slipmj) is refused in one line that names the first
setting that differs (:func:`other_settings`).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import yaml

from slipmj.errors import ConfigError, SlipmjError
from slipmj.experiments.schema import Experiment
from slipmj.experiments.schema.overrides import load, parse_override
from slipmj.experiments.store import CONFIG, RunFolder, sha256

#: Top-level sections dropped from a variant's key (``plant.lag_start`` -> ``lag_start``).
_SECTIONS = ("plant.", "sweep.", "gripper.", "vary.", "uncertainty.", "bounds.", "snapshots.")
#: A variant longer than this is cut and given a digest of the whole (characters).
MAX_VARIANT = 60
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def default_out_dir(exp: Experiment, variant: str = "") -> Path:
    """``runs/<name>_<backend>``, or ``runs/<name>_<backend>_<variant>``."""
    return Path("runs") / f"{exp.name}_{exp.backend.value}{'_' + variant if variant else ''}"


def _part(key: str, value: str) -> str:
    for section in _SECTIONS:
        if key.startswith(section) and key != section.rstrip("."):
            key = key[len(section) :]
            break
    value = _UNSAFE.sub("-", value.strip()).strip("-.") or "none"
    return f"{_UNSAFE.sub('-', key)}-{value}"


def variant(overrides: Iterable[str]) -> str:
    """The overrides ``["KEY=VALUE", ...]`` (backend left out) as a folder-name suffix:
    each ``key-value`` (the key without its section), joined by ``_``; over
    :data:`MAX_VARIANT` characters it is cut and ends in a digest of the whole, so two
    different sets of overrides never share a name."""
    parts = []
    for text in overrides:
        key, _, value = text.partition("=")
        if key.strip() != "backend":
            parts.append(_part(key.strip(), value))
    whole = "_".join(parts)
    if len(whole) <= MAX_VARIANT:
        return whole
    digest = hashlib.sha256(whole.encode("utf-8")).hexdigest()[:8]
    return f"{whole[: MAX_VARIANT - 9].rstrip('_-.')}-{digest}"


def variant_of(path, overrides: Sequence[str], exp: Experiment) -> str:
    """The variant of ``exp`` (the file ``path`` with ``overrides``): empty when the
    overrides change nothing but the backend, else :func:`variant` of them."""
    if not overrides:
        return ""
    backend_only = [o for o in overrides if parse_override(o, str(path))[0] == "backend"]
    try:
        own = load(path, backend_only)
    except ConfigError:  # the file needs the overrides to be valid: they are its variant
        return variant(overrides)
    return "" if own.to_yaml() == exp.to_yaml() else variant(overrides)


def _flat(node, prefix: str = "") -> dict[str, object]:
    if isinstance(node, dict):
        out: dict[str, object] = {}
        for k, v in node.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out or {prefix.rstrip("."): {}}
    return {prefix.rstrip("."): node}


def first_difference(there: str, here: str) -> str:
    """``key: A there, B here`` for the first setting in which two config.yaml texts
    differ (``key: missing there``), or "" when they are the same settings."""
    try:
        a, b = _flat(yaml.safe_load(there) or {}), _flat(yaml.safe_load(here) or {})
    except yaml.YAMLError:
        return "config.yaml: not readable as YAML there"
    for key in list(dict.fromkeys([*b, *a])):
        if a.get(key, "<missing>") != b.get(key, "<missing>"):
            was, now = a.get(key), b.get(key)
            if key not in a:
                return f"{key}: {now} here, not set there"
            if key not in b:
                return f"{key}: {was} there, not set here"
            return f"{key}: {was} there, {now} here"
    return ""


def other_settings(folder: RunFolder, config_text: str) -> str | None:
    """Why the finished run in ``folder`` is of other settings than ``config_text``;
    None when it is the same, or the folder holds no finished run."""
    recorded = folder.recorded_sha256(CONFIG)
    if recorded is None or recorded == sha256(config_text.encode("utf-8")):
        return None
    try:
        there = folder.config_text()
    except SlipmjError:  # damaged: the message says only that it differs
        there = ""
    return first_difference(there, config_text) or "config.yaml differs"
