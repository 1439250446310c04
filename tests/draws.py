"""How many examples the property tests draw: all they ask for in ``make test``, a quarter in ``make check``.

``settings`` is hypothesis's, but for ``max_examples``: where ``LABKIT_QUICK_PROPERTIES=1`` (the
Makefile's fast suite sets it) a test draws a quarter of the examples it asks for, and at least 10
(or all it asks for, when that is fewer); a test that names no number draws hypothesis's default,
or a quarter of it under the same setting (the ``quick`` profile, loaded in tests/conftest.py). The
whole suite, ``make test`` and so CI, draws every example; an ``@example`` runs in both.
"""

from __future__ import annotations

import os

from hypothesis import settings as _settings

#: Whether this run is the fast suite's.
QUICK = os.environ.get("LABKIT_QUICK_PROPERTIES") == "1"
#: The share of the examples each test asks for that the fast suite draws, and the fewest it draws.
SHARE, FEWEST = 0.25, 10


def drawn(asked: int) -> int:
    """How many examples a test that asks for ``asked`` draws in this run."""
    return max(min(asked, FEWEST), round(asked * SHARE)) if QUICK else asked


def settings(*args, max_examples: int | None = None, **kwargs) -> _settings:
    """hypothesis.settings, with ``max_examples`` as :func:`drawn` gives it."""
    if max_examples is not None:
        kwargs["max_examples"] = drawn(max_examples)
    return _settings(*args, **kwargs)
