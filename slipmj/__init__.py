"""slipmj: slip-suppression grip control (PI / monotonic PI) in a 1-D Coulomb model and MuJoCo."""

from slipmj.controllers import ControllerKind, PIController
from slipmj.plant import Plant, PlantError
from slipmj.results import RunResult

__all__ = ["ControllerKind", "PIController", "Plant", "PlantError", "RunResult"]
__version__ = "0.1.0"
