"""Experiment files: YAML in, a validated, typed, frozen :class:`Experiment` out.

How to write one: docs/experiments.md; every key, its type, default and range:
docs/reference.md, generated from these models (docs/gen_reference.py). Every problem
raises :class:`~slipmj.errors.ConfigError`, one line: ``FILE: KEY.PATH: what was expected``.

The parts: :mod:`.models` (the pydantic models), :mod:`.messages` (their errors in
slipmj's words), :mod:`.overrides` (YAML, ``--set KEY=VALUE`` and loading). What a run
computes from a validated file is :mod:`slipmj.experiments.plan`'s.
"""

from slipmj.errors import ConfigError
from slipmj.experiments.schema.models import Experiment, ExperimentKind
from slipmj.experiments.schema.overrides import apply_overrides, from_mapping, load

__all__ = ["ConfigError", "Experiment", "ExperimentKind", "apply_overrides", "from_mapping", "load"]
