"""The design's free choices explored: τ and T (and the fit) over a grid, each point through the lab pipeline.

A student chooses two numbers, the speed loop's time constant τ and the sample time T, and
(when the lab fits a step test) how the plant is fitted. Everything else follows from them:
the desired pole zp = e^(−T/τ), the controller's gain c0, the breakaway point and K, the
speed of the position loop and how hard it drives the motor. This module computes, for each
point of a grid of choices, what the book's chapters 3 to 5 compute for the lab's own one::

    from labkit import Lab, explore

    lab = Lab.load()
    ex = explore.exploration(lab)         # the grid (the lab's own values on it) and its windows
    f = ex.frame(ex.grid.lab)             # one point: lab.with_values(tau=..., T=..., fit=...)
    f.design.outer.K_break                # K, 1/s, as lab.with_values(...).design has it
    frames = ex.frames()                  # every point of the grid, in Grid.index order

A frame is :meth:`labkit.lab.Lab.with_values` of the lab at that point (its design and root
locus), and the same position loop's response to one set-point step: the largest step of the
lab's own set points, from rest, simulated by :func:`labkit.sim.simulate_linear` and measured
against the ±126 limit by :func:`labkit.saturation.drive_demand`. Each fit is computed once:
a frame gives the lab that fit's A and B (the numbers its design is made from), so that a
frame costs what its design and its simulation cost (about 20 ms on two shared cores, most of
it python-control's simulation), and a grid of a few hundred frames some seconds.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from labkit.design import Design
from labkit.errors import LabkitError, LabkitWarning
from labkit.lab import Lab
from labkit.locus import RootLocus, root_locus
from labkit.saturation import Demand, drive_demand
from labkit.sim import LinearSim, simulate_linear

__all__ = [
    "Choice",
    "Exploration",
    "Frame",
    "Grid",
    "SpeedStep",
    "T_GRID_S",
    "TAU_GRID_S",
    "exploration",
    "grid",
    "largest_step_counts",
]

#: The time constants τ of the grid, s: 20 to 80 ms in steps of 5 ms (the lab's own is added).
TAU_GRID_S = tuple(round(0.020 + 0.005 * i, 3) for i in range(13))
#: The sample times T of the grid, s: 2 to 16 ms, in steps of 1 ms up to 6 ms and of 2 ms above (the lab's
#: own is added). Every T of a step costs a simulation of the position loop for each τ and fit.
T_GRID_S = (0.002, 0.003, 0.004, 0.005, 0.006, 0.008, 0.010, 0.012, 0.014, 0.016)
#: The speed loop's step is shown for this many of the grid's largest τ.
SPEED_WINDOW_TAUS = 6.0
#: The position loop's step is shown for this many of the grid's largest τ (its double pole's
#: time constant is about 2τ, so that is about six of them).
POSITION_WINDOW_TAUS = 12.0


@dataclass(frozen=True)
class Choice:
    """One point of the grid: the student's choices.

    Attributes
    ----------
    tau_s : float
        The speed loop's time constant τ, s.
    T_s : float
        The sample time T, s.
    fit : str or None
        How the step test is fitted (``"graphical"``, ``"lsq"``); None when the lab gives A and B.
    """

    tau_s: float
    T_s: float
    fit: str | None


def _with(values: tuple[float, ...], own: float) -> tuple[float, ...]:
    """The grid's values with the lab's own added (once, in order)."""
    if any(math.isclose(v, own, rel_tol=1e-9) for v in values):
        return tuple(own if math.isclose(v, own, rel_tol=1e-9) else v for v in values)
    return tuple(sorted((*values, own)))


@dataclass(frozen=True)
class Grid:
    """The choices an explorer offers: every τ with every T (and every fit).

    Attributes
    ----------
    tau_s : tuple of float
        Time constants τ, s, ascending.
    T_s : tuple of float
        Sample times T, s, ascending.
    fits : tuple
        The fits (``("graphical", "lsq")``, the lab's own first), or ``(None,)`` when the lab
        gives A and B.
    lab : Choice
        The lab's own values (on the grid).
    """

    tau_s: tuple[float, ...]
    T_s: tuple[float, ...]
    fits: tuple[str | None, ...]
    lab: Choice

    def __len__(self) -> int:
        return len(self.tau_s) * len(self.T_s) * len(self.fits)

    def index(self, choice: Choice) -> int:
        """The place of a choice in :meth:`choices` (τ varies fastest, then T, then the fit).

        Raises
        ------
        LabkitError
            A choice that is not on the grid.
        """
        try:
            i, j, k = self.tau_s.index(choice.tau_s), self.T_s.index(choice.T_s), self.fits.index(choice.fit)
        except ValueError:
            raise LabkitError(f"{choice} is not on the explorer's grid") from None
        return (k * len(self.T_s) + j) * len(self.tau_s) + i

    def choices(self) -> Iterator[Choice]:
        """Every choice, in the order of :meth:`index`."""
        for fit in self.fits:
            for T in self.T_s:
                for tau in self.tau_s:
                    yield Choice(tau_s=tau, T_s=T, fit=fit)


def grid(lab: Lab, tau_s: tuple[float, ...] = TAU_GRID_S, T_s: tuple[float, ...] = T_GRID_S) -> Grid:
    """The grid of choices for a lab: ``tau_s`` × ``T_s`` (× its fits), with the lab's own values on it.

    Parameters
    ----------
    lab : Lab
    tau_s, T_s : tuple of float
        The time constants and sample times to offer, s (default :data:`TAU_GRID_S`, :data:`T_GRID_S`).

    Returns
    -------
    Grid
    """
    if lab.plant_given:
        fits: tuple[str | None, ...] = (None,)
    else:
        own = lab.config.design.fit
        fits = (own, *(m for m in lab.fits if m != own))
    return Grid(tau_s=_with(tuple(tau_s), lab.tau_s), T_s=_with(tuple(T_s), lab.T_s), fits=fits,
                lab=Choice(tau_s=lab.tau_s, T_s=lab.T_s, fit=fits[0]))


def largest_step_counts(lab: Lab) -> float:
    """The largest set-point step of the lab's set points (:attr:`labkit.lab.Lab.setpoints`), output counts.

    The set point before the first sample is 0, as for :func:`labkit.saturation.drive_demand`.
    """
    r = np.asarray(lab.setpoints.counts, dtype=float)
    steps = np.abs(np.diff(np.concatenate([[0.0], r])))
    if not steps.max() > 0.0:
        raise LabkitError(f"{lab.setpoints.path}: the set point never changes; there is no step to explore")
    return float(steps.max())


@dataclass(frozen=True)
class SpeedStep:
    """The speed loop's response to a unit step of speed request, F(z)'s samples.

    Attributes
    ----------
    time_s : numpy.ndarray
        k·T, s.
    speed_ratio : numpy.ndarray
        Motor speed over the requested speed (dimensionless), at the samples.
    """

    time_s: np.ndarray
    speed_ratio: np.ndarray


@dataclass(frozen=True, eq=False)
class Frame:
    """One choice through the lab pipeline.

    Attributes
    ----------
    choice : Choice
    design : labkit.design.Design
        ``lab.with_values(...)``'s design: plant, speed loop (zp, c0 ...) and position loop (K).
    locus : labkit.locus.RootLocus
        Its root locus (breakaway point and K, the stability limit).
    speed : SpeedStep
        F(z)'s step response.
    step : labkit.sim.LinearSim
        The linear position loop's response to one set-point step of :attr:`Exploration.step_counts`
        from rest (output counts, drive in volts).
    demand : labkit.saturation.Demand
        That step's drive against the rig's ±126 limit (its one entry in ``steps``).
    warnings : tuple of str
        What the design's plausibility checks said about this choice (:class:`labkit.errors.LabkitWarning`);
        empty for a plausible design.
    """

    choice: Choice
    design: Design
    locus: RootLocus
    speed: SpeedStep
    step: LinearSim
    demand: Demand
    warnings: tuple[str, ...]

    @property
    def K_per_s(self) -> float:
        """The position gain K typed into the rig, 1/s."""
        return self.design.outer.K_break

    @property
    def peak_pwm(self) -> float:
        """The largest drive the step asks for, PWM units (neither rounded nor clipped)."""
        return self.demand.steps[0].peak_pwm


@dataclass(frozen=True, eq=False)
class Exploration:
    """A lab's explorer: its grid, the fixed windows its figures use, and its frames.

    Attributes
    ----------
    lab : Lab
    grid : Grid
    step_counts : float
        The set-point step the position loop is shown for: the largest of the lab's set points, counts.
    speed_window_s : float
        How long the speed loop's step is shown, s (:data:`SPEED_WINDOW_TAUS` of the largest τ).
    position_window_s : float
        How long the position loop's step is shown, s (:data:`POSITION_WINDOW_TAUS` of the largest τ).
    """

    lab: Lab
    grid: Grid
    step_counts: float
    speed_window_s: float
    position_window_s: float

    @cached_property
    def _plants(self) -> dict[str | None, dict[str, float]]:
        """Each fit's A and B (computed once), as ``lab.with_values`` takes them."""
        if self.lab.plant_given:
            return {None: {}}
        return {m: {"A": f.A_counts_per_s_per_V, "B": f.B_s} for m, f in self.lab.fits.items()}

    def lab_at(self, choice: Choice) -> Lab:
        """The lab with a choice's values: ``lab.with_values(tau=..., T=...)`` with that fit's A and B.

        Its design is ``lab.with_values(tau=..., T=..., fit=...)``'s: the same A and B, T, τ and
        gear ratio (the fit is not computed again).
        """
        return self.lab.with_values(tau=choice.tau_s, T=choice.T_s, **self._plants[choice.fit])

    def frame(self, choice: Choice) -> Frame:
        """One choice (on the grid or not) through the pipeline.

        Parameters
        ----------
        choice : Choice

        Returns
        -------
        Frame
        """
        if choice.fit not in self._plants:
            raise LabkitError(f"fit={choice.fit!r}: this lab has {', '.join(map(repr, self._plants))}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", LabkitWarning)
            lab = self.lab_at(choice)
            design = lab.design
        said = tuple(str(w.message) for w in caught if issubclass(w.category, LabkitWarning))
        for w in caught:  # anything else is not ours to swallow
            if not issubclass(w.category, LabkitWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        import control

        T, inner = choice.T_s, design.inner
        t_speed = np.arange(int(round(self.speed_window_s / T)) + 1) * T
        speed = np.asarray(control.forced_response(inner.F, T=t_speed, U=np.ones(t_speed.size)).outputs,
                           dtype=float).reshape(-1)
        controller = lab.controller
        n_step = int(round(self.position_window_s / T)) + 1
        step = simulate_linear(inner, controller.two_K, lab.gear_ratio, np.full(n_step, self.step_counts), T_s=T)
        return Frame(choice=choice, design=design, locus=root_locus(design.outer),
                     speed=SpeedStep(time_s=t_speed, speed_ratio=speed), step=step,
                     demand=drive_demand(step, controller), warnings=said)

    def frames(self) -> tuple[Frame, ...]:
        """Every choice of the grid, in the order of :meth:`Grid.index`."""
        return tuple(self.frame(c) for c in self.grid.choices())


def exploration(lab: Lab, tau_s: tuple[float, ...] = TAU_GRID_S, T_s: tuple[float, ...] = T_GRID_S) -> Exploration:
    """A lab's explorer over ``tau_s`` × ``T_s`` (see :func:`grid`).

    Parameters
    ----------
    lab : Lab
    tau_s, T_s : tuple of float
        The time constants and sample times to offer, s.

    Returns
    -------
    Exploration
    """
    g = grid(lab, tau_s, T_s)
    tau_max = max(g.tau_s)
    return Exploration(lab=lab, grid=g, step_counts=largest_step_counts(lab),
                       speed_window_s=SPEED_WINDOW_TAUS * tau_max, position_window_s=POSITION_WINDOW_TAUS * tau_max)
