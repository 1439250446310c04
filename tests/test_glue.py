"""labkit.glue: numbers as floats, transfer functions as LaTeX, tables, figures."""

from __future__ import annotations

import re

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit import glue


# ---------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    ("x", "want"),
    [(np.float64(1.25), 1.25), (np.float32(1.25), 1.25), (np.array(1.25), 1.25), (np.array([1.25]), 1.25),
     (1.25, 1.25), (5, 5.0)],
)
def test_as_float_gives_a_plain_python_float(x, want):
    value = glue.as_float(x)
    assert type(value) is float
    assert value == want
    assert repr(value) == repr(want)  # not "np.float64(1.25)"


@pytest.mark.parametrize("bad", [np.array([1.0, 2.0]), "1.0", None, 1 + 2j])
def test_as_float_refuses_what_is_not_one_real_number(bad):
    with pytest.raises(TypeError):
        glue.as_float(bad)


@pytest.mark.parametrize(
    ("x", "digits", "expected"),
    [
        (0.3641, 5, "0.36410"),  # trailing zero kept (the report's style)
        (11666.666, 5, "11667"),
        (3.728e-5, 4, "0.00003728"),
        (9.99996, 5, "10.000"),  # rounding carries into the next decade
        (-0.08781, 4, "-0.08781"),
        (0.0, 3, "0.00"),
        (1.0e-7, 3, "1.00 \\times 10^{-7}"),
        (2.5e7, 2, "2.5 \\times 10^{7}"),
        (111.39, 5, "111.39"),
    ],
)
def test_fmt_significant_figures(x, digits, expected):
    assert glue.fmt(x, digits) == expected


def test_fmt_trim_and_plain_text():
    assert glue.fmt(1.0, 5, trim=True) == "1"
    assert glue.fmt(0.5, 5, trim=True) == "0.5"
    assert glue.fmt(1.0e-7, 3, latex=False) == "1.00×10^-7"
    with pytest.raises(ValueError):
        glue.fmt(1.0, 0)


@settings(deadline=None)
@given(st.floats(min_value=-1e5, max_value=1e5, allow_nan=False).filter(lambda v: abs(v) > 1e-4),
       st.integers(min_value=1, max_value=8))
def test_fmt_round_trips_to_the_stated_precision(x, digits):
    s = glue.fmt(x, digits, latex=False)
    back = float(s)
    assert abs(back - x) <= 0.5 * 10.0 ** (np.floor(np.log10(abs(back) if back else abs(x))) - digits + 1) * 1.0001
    significant = s.lstrip("-").replace(".", "").lstrip("0")
    if "." in s:
        assert len(significant) == digits
    else:  # an integer: trailing zeros of e.g. "120" are not significant figures
        assert len(significant.rstrip("0")) <= digits


# ---------------------------------------------------------------- polynomials
_TERM = re.compile(r"([+-])?\s*([0-9.]+(?: \\times 10\^\{-?\d+\})?)?\s*(z(?:\^\{(\d+)\})?)?")


def parse_poly(tex: str, var: str = "z") -> dict[int, float]:
    """Read poly_latex output back into {power: coefficient} (an independent reader)."""
    out: dict[int, float] = {}
    s = tex.replace(" ", "")
    for sign, num, has_var, power in re.findall(r"([+-]?)([0-9.]*(?:\\times10\^\{-?\d+\})?)(" + var + r"(?:\^\{(\d+)\})?)?", s):
        if not num and not has_var:
            continue
        if "\\times10^" in num:
            mant, exp = num.split("\\times10^")
            value = float(mant) * 10.0 ** int(exp.strip("{}"))
        else:
            value = float(num) if num else 1.0
        p = int(power) if power else (1 if has_var else 0)
        out[p] = -value if sign == "-" else value
    return out


def test_poly_latex_of_the_reports_controller():
    # Gc(z) numerator and denominator of the report (eq. 12)
    assert glue.poly_latex([0.36410, -0.34429, 0.0]) == "0.3641 z^{2} - 0.34429 z"
    assert glue.poly_latex([1.0, -0.91219, -0.08781]) == "z^{2} - 0.91219 z - 0.08781"
    assert glue.poly_latex([8.9482], var="s") == "8.9482"
    assert glue.poly_latex([0.0, 0.0]) == "0"
    assert glue.poly_latex([-1.0, 0.0, 2.0], var="s") == "-s^{2} + 2"


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(min_value=-50, max_value=50, allow_nan=False), min_size=1, max_size=5))
def test_poly_latex_reads_back_to_the_coefficients(coeffs):
    coeffs = [c if abs(c) > 1e-3 else 0.0 for c in coeffs]
    tex = glue.poly_latex(coeffs, digits=6)
    back = parse_poly(tex)
    trimmed = np.trim_zeros(np.asarray(coeffs), "f")
    n = len(trimmed) - 1
    for i, c in enumerate(trimmed):
        assert back.get(n - i, 0.0) == pytest.approx(c, rel=1e-5, abs=1e-9)


def test_factors_latex():
    assert glue.factors_latex([1.0, -0.08781]) == "(z - 1)(z + 0.08781)"
    assert glue.factors_latex([0.0, 0.94559]) == "z(z - 0.94559)"
    assert glue.factors_latex([0.5, 0.5]) == "(z - 0.5)^{2}"
    # a complex pair becomes one quadratic: (z - 0.5 ± 0.5j) -> z^2 - z + 0.5
    assert glue.factors_latex([0.5 + 0.5j, 0.5 - 0.5j]) == "(z^{2} - z + 0.5)"
    assert glue.factors_latex([]) == ""


# ---------------------------------------------------------------- transfer functions
def _report_gc():
    return control.tf([0.36410, -0.34429, 0.0], [1.0, -0.91219, -0.08781], 0.008)


def test_tf_latex_poly_form_of_the_reports_gc():
    tex = glue.tf_latex(_report_gc(), lhs="G_c(z)")
    assert tex == r"G_c(z) = \frac{0.3641 z^{2} - 0.34429 z}{z^{2} - 0.91219 z - 0.08781}"


def test_tf_latex_zpk_form_matches_the_reports_factored_gc():
    # report eq. 15: 0.36410 z (z - 0.94559) / ((z - 1)(z + 0.08781)); the report's rounded
    # coefficients put the zero at 0.34429/0.36410 = 0.94559 and the poles at 1 and -0.08781.
    tex = glue.tf_latex(_report_gc(), form="zpk")
    assert tex == r"\frac{0.3641\,z(z - 0.94559)}{(z - 1)(z + 0.08781)}"


def test_tf_latex_continuous_plant_uses_s():
    gp = control.tf([8.9482], [0.143, 1.0, 0.0])
    assert glue.tf_latex(gp, monic=False) == r"\frac{8.9482}{0.143 s^{2} + s}"
    # zpk: 8.9482/0.143 = 62.575, pole at -1/0.143 = -6.993
    assert glue.tf_latex(gp, form="zpk") == r"\frac{62.575}{s(s + 6.993)}"


def test_tf_latex_refuses_an_unknown_form():
    with pytest.raises(ValueError):
        glue.tf_latex(_report_gc(), form="state-space")


def test_tf_coeffs():
    num, den, dt = glue.tf_coeffs(_report_gc())
    np.testing.assert_allclose(num, [0.36410, -0.34429, 0.0])
    np.testing.assert_allclose(den, [1.0, -0.91219, -0.08781])
    assert dt == 0.008
    assert glue.tf_coeffs(control.tf([1.0], [1.0, 1.0]))[2] is None


# ---------------------------------------------------------------- tables
def test_markdown_table_shape_and_cells():
    md = glue.markdown_table(["quantity", "value"], [["A", 11666.67], ["B", None]], digits=5)
    lines = md.splitlines()
    assert lines[0] == "| quantity | value |"
    assert lines[1] == "|---|---|"
    assert lines[2] == "| A | 11667 |"
    assert lines[3] == "| B | – |"
    with pytest.raises(ValueError):
        glue.markdown_table(["a", "b"], [[1.0]])


def test_step_table_rows_from_segment_metrics():
    from labkit.metrics import segment_metrics

    # a first-order response to 0 -> 1000 -> 200 with a time constant of 0.1 s: rise time
    # 0.1·ln 9 = 219.7 ms and settling 0.1·ln 50 = 391.2 ms, whatever the step's size
    t = np.arange(0.0, 4.0, 0.001)
    sp = np.where(t < 2.0, 1000.0, 200.0)
    y = np.where(t < 2.0, 1000.0 * (1.0 - np.exp(-t / 0.1)), 200.0 + 800.0 * np.exp(-(t - 2.0) / 0.1))
    segs = {"first order": segment_metrics(t, sp, y), "never moves": segment_metrics(t, sp, np.zeros_like(t))}
    rows = glue.step_table_rows(segs)
    assert len(rows) == 4 and all(len(r) == len(glue.STEP_TABLE_HEADER) for r in rows)
    assert rows[0] == ["0 → 1000", "first order", "220", "391", "0.0", "0"]
    assert rows[1][:2] == ["0 → 1000", "never moves"] and rows[1][2:4] == ["–", "–"] and rows[1][5] == "1000"
    assert rows[2][:4] == ["1000 → 200", "first order", "220", "391"]
    assert [r[1] for r in glue.step_table_rows(segs, n_steps=1)] == ["first order", "never moves"]


# ---------------------------------------------------------------- gluing
@pytest.fixture()
def glued(monkeypatch):
    """Records what labkit.glue hands to IPython's display: (name, display bundle)."""
    calls: list[tuple[str, dict]] = []

    def fake_display(bundle, metadata):
        calls.append((metadata["scrapbook"]["name"], bundle))

    monkeypatch.setattr(glue, "_display", fake_display)
    return calls


def test_glue_payload_is_what_myst_nb_writes(monkeypatch):
    """labkit.glue writes the same display message as myst_nb.glue(..., display=False)."""
    import myst_nb.ext.glue as mg
    from IPython.display import Math

    theirs, ours = [], []
    monkeypatch.setattr(mg, "ipy_display", lambda bundle, raw, metadata: theirs.append((bundle, metadata)))
    monkeypatch.setattr(glue, "_display", lambda bundle, metadata: ours.append((bundle, metadata)))
    for name, value in [("K", 111.39), ("eq", Math("z^2")), ("s", "text")]:
        mg.glue(name, value, display=False)
        glue._glue(name, value)
    assert ours == theirs
    assert all(k.startswith(glue.GLUE_PREFIX) for bundle, _ in ours for k in bundle)


def test_number_glues_a_float_without_display(glued):
    assert glue.number("K", np.float64(111.39)) is None  # a cell ending in a glue shows nothing
    assert glued == [("K", {glue.GLUE_PREFIX + "text/plain": "111.39"})]


def test_math_eq_glues_ipython_math_with_latex(glued):
    glue.tf_eq("Gc", _report_gc(), "G_c(z)")
    name, bundle = glued[0]
    assert name == "Gc"
    latex = bundle[glue.GLUE_PREFIX + "text/latex"]
    assert latex.startswith("$") and "0.91219" in latex


def test_table_glues_markdown(glued):
    glue.table("tab", ["a"], [[1.5]])
    assert glued[0][1][glue.GLUE_PREFIX + "text/markdown"].startswith("| a |")


def test_markdown_glues_text_markdown(glued):
    glue.markdown("code", "```toml\nx = 1\n```")
    name, bundle = glued[0]
    assert name == "code"
    assert bundle[glue.GLUE_PREFIX + "text/markdown"] == "```toml\nx = 1\n```"


def test_figure_is_glued_then_closed(glued):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, _ = plt.subplots(figsize=(4.0, 3.0), dpi=50)
    glue.figure("fig", fig)
    name, bundle = glued[0]
    assert name == "fig"
    assert not plt.fignum_exists(fig.number)
    png = bundle[glue.GLUE_PREFIX + "image/png"]
    import base64

    raw = base64.b64decode(png) if isinstance(png, str) else png
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    # width and height in the PNG header: the figure's size times its dpi (200 x 150 px)
    assert int.from_bytes(raw[16:20], "big") == 200 and int.from_bytes(raw[20:24], "big") == 150
