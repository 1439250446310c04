"""labkit.display: figures and listings (the formatters of each chapter's values are tested in
tests/test_display_design.py, test_display_runs.py and test_display_published.py)."""

from __future__ import annotations

from labkit import display


def test_figure_is_one_png_and_closes_the_figure():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    shown = display.figure(fig)
    assert shown._repr_png_().startswith(b"\x89PNG")
    assert not plt.fignum_exists(fig.number)
    fig2, ax2 = plt.subplots()
    ax2.plot([0, 1], [0, 1])
    assert display.figure(fig2).png == shown.png  # the same figure gives the same bytes


def test_listing_fences_are_longer_than_any_run_of_backticks():
    shown = display.listing("a ```` b", "toml")._repr_markdown_()
    assert shown.startswith("`````toml\n") and shown.endswith("\n`````")
