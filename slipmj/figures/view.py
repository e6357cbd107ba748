"""What a figure knows of the run it draws, beyond its results: :class:`RunView`.

The figures of a run read its results (:class:`~slipmj.core.groups.Group`: case,
controller, RunResult, front) and these few facts of its experiment file, typed and flat,
never the validated experiment itself (a layer above): what they show is then what this
view holds. :func:`slipmj.experiments.catalog.view_of` makes it from an experiment.
"""

from __future__ import annotations

from dataclasses import dataclass

from slipmj.core.plant import Plant
from slipmj.gripper.settings import GripperSettings


@dataclass(frozen=True)
class RunView:
    """The experiment as its figures see it.

    Attributes:
      name, description: the file's.
      backend: ``"1d"`` or ``"mujoco"``.
      plant: the file's (nominal) plant.
      duration: each run's length, s.
      kp, ki: the gain axes, N s/m and N/m (a search's: its box's ends).
      method: the 1-D method asked (``auto``, ...).
      dt: the step given (the 1-D integrator's or MuJoCo's), s, or None.
      searched: the gains were found by a search (``sweep.method: search``), not a grid;
        ``budget`` simulations per controller and case, from ``seed``.
      bounds: the feasible rectangle ``(max_force N, max_slip m)``, or None.
      members: the plants of its uncertainty set (0: none; the figures then show the
        worst case over them).
      scene: the MuJoCo scene the file names, or None (the bar).
      gripper: the MuJoCo gripper's settings the file gives, or None.
    """

    name: str
    description: str
    backend: str
    plant: Plant
    duration: float
    kp: tuple[float, ...]
    ki: tuple[float, ...]
    method: str = "auto"
    dt: float | None = None
    searched: bool = False
    budget: int = 0
    seed: int = 0
    bounds: tuple[float, float] | None = None
    members: int = 0
    scene: str | None = None
    gripper: GripperSettings | None = None

    @property
    def title(self) -> str:
        """What the run is called in titles: its description, else its name."""
        return self.description or self.name
