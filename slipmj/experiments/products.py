"""What a run draws from its finished results: figures and MuJoCo snapshots.

Products come after the numbers: the runner writes the config, the tables and the
manifest first, then draws, then :func:`seal` adds the pictures to the manifest. A
figure that fails to draw never costs the results; readers take a picture as the run's
only once it is sealed (:mod:`slipmj.experiments.store`).
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from slipmj.core.groups import Group
from slipmj.errors import UnavailableError
from slipmj.experiments import catalog
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import Experiment
from slipmj.experiments.store import RunFolder


def choose_gl(exp: Experiment) -> UnavailableError | None:
    """Chooses MuJoCo's GL library if ``exp`` asks for snapshots; the error if none works.

    MuJoCo reads ``MUJOCO_GL`` once, when it is imported, and a MuJoCo sweep imports it:
    choosing after the sweep would be too late (the user would have to set MUJOCO_GL).
    """
    if exp.snapshots is None:
        return None
    from slipmj.gripper.gl import select_gl_library

    try:
        select_gl_library()
    except UnavailableError as err:
        return err
    return None


def figures(exp: Experiment, groups: Sequence[Group], folder: RunFolder) -> list[Path]:
    """Draws the figures ``exp`` names (:mod:`slipmj.experiments.catalog`, the table of
    them) into figures/, in that order; returns their paths."""
    from slipmj.figures.canvas import save_figure

    return [
        save_figure(catalog.BY_NAME[name].build(exp, groups), folder.figures_dir / f"{name}.png")
        for name in exp.figures
    ]


def snapshots(
    work: RunPlan, folder: RunFolder, *, reuse: bool, gl_error: UnavailableError | None = None
) -> list[Path]:
    """Renders the MuJoCo grasp of every (case, controller, gain pair) into snapshots/.

    Pictures are always of the MuJoCo model, whatever the experiment's backend. With
    ``reuse`` (the folder's last finished run had this very config), a gain pair whose
    pictures are there already is not rendered again; otherwise they show another run.
    ``gl_error``: why no GL library works (:func:`choose_gl`), then there are none.
    """
    exp = work.exp
    if exp.snapshots is None:
        return []
    if gl_error is not None:
        warnings.warn(f"no snapshots: {gl_error}", stacklevel=2)
        return []
    from slipmj.gripper import render

    beside: Callable[..., Path] | None = None
    if exp.snapshots.series:
        from slipmj.figures.grasp import frame_beside_series

        beside = frame_beside_series

    snap_dir = folder.snapshots_dir
    written: list[Path] = []
    kp_all, ki_all = work.gains
    for case in work.cases:
        for ctrl in work.controllers:
            for kp, ki in zip(kp_all, ki_all):
                tag = f"{case.label + '_' if case.label else ''}{ctrl.name}_kp{kp:g}_ki{ki:g}_"
                tag = re.sub(r"[^A-Za-z0-9_.+-]+", "-", tag)  # a safe file name
                done = sorted(snap_dir.glob(f"{tag}*.png")) if reuse else []
                if done:
                    written.extend(done)
                    continue
                result = render.render_run(
                    ctrl,
                    kp,
                    ki,
                    case.plant,
                    exp.duration,
                    snap_dir,
                    prefix=tag,
                    cameras=exp.snapshots.cameras or None,
                    width=exp.snapshots.width,
                    height=exp.snapshots.height,
                    beside=beside,
                    timestep=exp.dt,
                    settings=work.gripper_for(case),
                )
                written.extend(result.snapshots)
    return written


def seal(folder: RunFolder, names: Sequence[str]) -> None:
    """Adds the files ``names`` (relative to the folder, written after its manifest) to
    its manifest, so readers take them as part of that run. The caller holds the
    folder's writer lock."""
    fresh = RunFolder(folder.path)  # a RunFolder caches the manifest it read
    listed = list(fresh.manifest() or {})
    fresh.write_manifest(list(dict.fromkeys(listed + list(names))))
