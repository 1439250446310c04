"""The workbook's one plotting style, and the chapters' figures.

- :mod:`~labkit.plots.style`: sizes, fonts, colours and line styles of each kind of signal,
  :func:`figure` and :func:`finish` (legend above the axes, off the data);
- :mod:`~labkit.plots.plant`: the rig, the step test and its fits, the discrete plant (chapters 0-2);
- :mod:`~labkit.plots.loops`: the speed loop, the root locus, the block diagram, the drive (chapters 3-5);
- :mod:`~labkit.plots.runs`: a Part's run beside the models, the verdict, the gap shares, the sweep
  (chapters 6-7);
- :mod:`~labkit.plots.published`: the published report's design (chapters 8-9);
- :mod:`~labkit.plots.explorer`: the explorer's figure, as SVG (chapter 10).

Each figure function takes labkit's results and returns a matplotlib Figure;
:func:`labkit.display.figure` shows it in a notebook. Everything public is imported here.
"""

from labkit.plots.style import (
    COLORS,
    DPI,
    family_styles,
    FIGSIZE,
    FIGSIZE_SQUARE,
    FIGSIZE_TALL,
    figure,
    finish,
    FONT_PT,
    LINESTYLES,
    plot_signal,
    pole_zero,
    style_of,
    unit_circle,
    use_style,
)
from labkit.plots.plant import (
    pole_zero_maps,
    rig_schematic,
    step_test_fits,
    velocity_plant_step,
)
from labkit.plots.loops import (
    block_diagram,
    DIAGRAM_SIZE,
    disturbance_step,
    drive_demand,
    linear_simulation,
    LOCUS_SIZE,
    root_locus,
    speed_loop_step,
)
from labkit.plots.runs import (
    gap_share_bars,
    OVERLAY_SIZE,
    robustness_sweep,
    run_overlay,
    verdict_evidence,
)
from labkit.plots.explorer import (
    ExplorerFigure,
    explorer_figure,
)
from labkit.plots.published import (
    audit_locus,
    cancellations,
)

__all__ = [
    "audit_locus",
    "block_diagram",
    "cancellations",
    "COLORS",
    "DIAGRAM_SIZE",
    "disturbance_step",
    "DPI",
    "drive_demand",
    "ExplorerFigure",
    "explorer_figure",
    "family_styles",
    "FIGSIZE",
    "FIGSIZE_SQUARE",
    "FIGSIZE_TALL",
    "figure",
    "finish",
    "FONT_PT",
    "gap_share_bars",
    "linear_simulation",
    "LINESTYLES",
    "LOCUS_SIZE",
    "OVERLAY_SIZE",
    "plot_signal",
    "pole_zero",
    "pole_zero_maps",
    "rig_schematic",
    "robustness_sweep",
    "root_locus",
    "run_overlay",
    "speed_loop_step",
    "step_test_fits",
    "style_of",
    "unit_circle",
    "use_style",
    "velocity_plant_step",
    "verdict_evidence",
]
