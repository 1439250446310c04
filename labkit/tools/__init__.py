"""The book's tooling, apart from the design chain: what checks a lab and the chapters before a build
(:mod:`~labkit.tools.preflight`, ``python -m labkit.tools.preflight``), what prints the built report
as the student's hand-in (:mod:`~labkit.tools.handin`, ``make pdf``) and chapter 10's explorer, its
page and its live view (:mod:`~labkit.tools.explorer`, with its script and stylesheet as package
data). The build's Sphinx extensions are in ``book/_ext``. Nothing in the design chain, the lab or
the display imports these modules.
"""
