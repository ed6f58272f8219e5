"""Triggers and updaters: what acts on a simulation between steps, and when (HOOMD style).

A trigger is a plain function of the step number that says whether something acts at
that step; :class:`Periodic` also tells the run loop the next step at which it fires, so
that the numba kernel can run every step in between without returning to Python.  An
updater changes the simulation (e.g. its activity) at the steps its trigger fires:
before the step is taken (see :meth:`vertexflow.dynamics.Simulation.run`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from ..validation import require_integer


class Periodic:
    """Fires at the steps ``phase + k * period`` (k = 0, 1, ...)."""

    def __init__(self, period: int, phase: int = 0):
        self.period = require_integer("period", period, 1)
        self.phase = require_integer("phase", phase, 0)

    def __call__(self, step: int) -> bool:
        return step >= self.phase and (step - self.phase) % self.period == 0

    def next_step(self, step: int) -> int:
        """The first step >= ``step`` at which this trigger fires."""
        if step <= self.phase:
            return self.phase
        return self.phase - (-(step - self.phase) // self.period) * self.period

    def __repr__(self) -> str:
        return f"Periodic(period={self.period}, phase={self.phase})"


class Updater(ABC):
    """Something that acts on a simulation at the steps ``trigger`` fires.

    Subclasses set :attr:`trigger` (a :class:`Periodic`) and implement :meth:`update`;
    :meth:`attach` is called when a run starts (e.g. to bring a resumed simulation into
    the updater's state).
    """

    trigger: Periodic

    def attach(self, sim) -> None:
        """Prepare ``sim`` at the start of a run; the base class does nothing."""

    @abstractmethod
    def update(self, sim) -> None:
        """Act on ``sim`` (called before the step ``sim.step`` when the trigger fires)."""


class Writer:
    """Receives the records of a run (see :meth:`vertexflow.dynamics.Simulation.run`).

    :meth:`attach` is called when a run starts (to refuse an incompatible simulation),
    :meth:`record` at every record step with the observables, the T1 flips since the
    previous record and the tissue, :meth:`record_t1` with the flips of a run that ends
    (or blows up) between records; :meth:`has_step` says whether a step is already
    stored (so that a resumed run does not record it twice).  The base class stores
    nothing.
    """

    def attach(self, sim) -> None:
        """Check that this writer can record ``sim``; the base class accepts any."""

    def has_step(self, step: int) -> bool:
        return False

    def record(self, observables, flips, tissue) -> None:
        """Store one record."""

    def record_t1(self, flips) -> None:
        """Store flips that come without a record."""
