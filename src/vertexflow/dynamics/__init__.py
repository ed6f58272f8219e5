"""The dynamics room: the run loop with its writers and updaters, the stress-free
preparation, and protocols that act as updaters."""

from .preparation import PreparationReport, prepare_stress_free
from .protocols import ActivityRamp, ShapeRamp, activity_betas, shape_ramp, shape_ramp_of
from .simulation import Simulation
from .triggers import Periodic, Updater, Writer

__all__ = ["Simulation", "Periodic", "Updater", "Writer", "prepare_stress_free",
           "PreparationReport", "ActivityRamp", "activity_betas", "ShapeRamp", "shape_ramp",
           "shape_ramp_of"]
