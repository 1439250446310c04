"""Each non-ideality of the virtual rig alone, on a Part's set-point steps: what moves a step's time.

Chapter 6 explains a result that differs from the design's (a step the run rises faster on than
the linear model, say) by the virtual rig: the model with every non-ideality off, and with each one
switched on alone, on the Part's run (its set points, controller and encoder-slip phase, as
:func:`labkit.rig.gap_shares` replays it). :func:`step_alone` gives each of those models' step
measures; which one moves a step towards the run is then read off them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

__all__ = ["StepAlone", "step_alone"]


@dataclass(frozen=True)
class StepAlone:
    """The virtual rig's step measures on a Part's run, with no non-ideality and with each alone.

    Attributes
    ----------
    none : tuple of labkit.metrics.StepMetrics
        Every switch off (a linear model with the rig's own first-order physics).
    alone : mapping of str to tuple of StepMetrics
        By switch (:meth:`labkit.rig.Switches.names`): only that one on.
    """

    none: tuple
    alone: Mapping[str, tuple]

    def nearest(self, index: int, target_s: float, measure: str = "rise_time_s") -> str:
        """The switch whose model, alone, comes nearest ``target_s`` in ``measure`` on step ``index``."""
        def gap(name: str) -> float:
            value = getattr(self.alone[name][index], measure)
            return float("inf") if value is None else abs(value - target_s)

        return min(self.alone, key=gap)


def step_alone(part: Any) -> StepAlone:
    """The virtual rig on a Part's run with no non-ideality, and with each alone (:class:`StepAlone`).

    Parameters
    ----------
    part : labkit.lab.Part
        Its run (the predicted one before the session), arm, controller and the encoder-slip phase
        of its gap shares.

    Returns
    -------
    StepAlone
    """
    from labkit.lab.prediction import physics_step_s
    from labkit.rig import IDEAL, sweep

    names = IDEAL.names()
    switches = (IDEAL, *(dataclasses.replace(IDEAL, **{n: True}) for n in names))
    s = sweep(part.run_frame, part.arm_mm, part.controller, (part.arm_mm,), switches=switches,
              slip_phase_counts=part.gap_shares.slip_phase_counts, warn=False, dt_s=physics_step_s(part.T_s))
    return StepAlone(none=s.measures(part.arm_mm, switches=IDEAL),
                     alone=MappingProxyType({n: s.measures(part.arm_mm, switches=sw) for n, sw in zip(names, switches[1:])}))
