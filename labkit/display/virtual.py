"""The virtual rig beside a run, as chapter 6 shows it: the table of each non-ideality's share of the gap."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from labkit.display.numbers import Format, Number, number
from labkit.display.tables import Table, table

__all__ = [
    "SHARE",
    "gap_table",
]


#: A share of the gap, in % with one decimal and its sign (the shares can be negative).
SHARE = Format(sig=None, decimals=1, unit="%", scale=100.0, small=0.0, sign=True)


def gap_table(gs: Any, labels: Mapping[str, str], header: Sequence[str], ends: tuple[str, str]) -> Table:
    """Each non-ideality of the virtual rig switched on alone: its distance to the run and its share of the gap.

    Parameters
    ----------
    gs : labkit.rig.GapShares
    labels : mapping of str to str
        What each switch (:meth:`labkit.rig.Switches.names`) is called.
    header : sequence of str
        Four column titles: what is switched on, its RMS distance to the run (counts), its
        share of the gap (%), the full model's distance with only that one off (counts).
    ends : (str, str)
        What the first row (every switch off) and the last (every switch on) are called.

    Returns
    -------
    Table
        One row for the linear model (all off), one per non-ideality (largest share first,
        :attr:`labkit.rig.GapShares.order`) and one for the full model (all on); the shares
        signed, and "–" in every row when the full model is no closer than the linear one.
    """
    usable = gs.usable

    def share(x: float) -> Number | None:
        return Number(x, SHARE) if usable else None

    rows = [(ends[0], number(gs.linear_rms_counts, "counts"), share(0.0), None)]
    rows += [(labels.get(n, n), number(gs.alone_rms_counts[n], "counts"), share(gs.share[n]),
              number(gs.without_rms_counts[n], "counts")) for n in gs.order]
    rows.append((ends[1], number(gs.full_rms_counts, "counts"), share(1.0), None))
    return table(header, rows)
