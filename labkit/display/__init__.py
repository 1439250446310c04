"""How the workbook shows its values: numbers, equations, tables, figures and sentences.

Every chapter is read in two places, the built book (myst-nb) and JupyterLab (with
jupyterlab-myst), and both must show the same thing. The objects made here show themselves
the same way in both:

- a :class:`Number` is plain text (``{eval}`v.K``` in a sentence gives ``111.40``), with one
  format per kind of quantity across the book (:data:`FORMATS`);
- an :class:`Equation` is LaTeX (the output of a code cell, or ``{eval}`` inline);
- a :class:`Table` is a Markdown table;
- a :class:`Figure` is a PNG, rendered once;
- a :class:`Text` is a sentence, shown without quotes; :class:`Markdown`, :class:`Block` and
  :class:`Note` are rendered Markdown (lists, listings, admonitions).

Nothing else in labkit knows how a value is shown in a notebook: the rest of the package
returns plain numbers, dataclasses and python-control transfer functions, and the chapters
pass them through here. The package's modules:

- :mod:`~labkit.display.numbers`: formats, numbers and sentences;
- :mod:`~labkit.display.equations`: LaTeX of transfer functions and of the design's equations;
- :mod:`~labkit.display.tables`: tables, listings and admonitions;
- :mod:`~labkit.display.figures`: a figure as PNG;
- :mod:`~labkit.display.steps`: set-point steps labelled and tabled;
- :mod:`~labkit.display.checklist`: the lab checklist's numbers as typed and its table of files (chapter 11);
- :mod:`~labkit.display.files`: the lab's files, the rig's scales, the lab file and its commands;
- :mod:`~labkit.display.plant`: the tables of the step fits and the zero-order hold's terms (chapters 1-2);
- :mod:`~labkit.display.loops`: the root locus's numbers, the rig's inputs, the drive's table (chapters 3-5);
- :mod:`~labkit.display.runs`: a Part's plant and controller, and the tables of its checks and comparisons (chapters 6-7);
- :mod:`~labkit.display.virtual`: the table of the virtual rig's gap shares (chapter 6);
- :mod:`~labkit.display.stages`: the markers that show a Markdown cell only in its case (``only``);
- :mod:`~labkit.display.published`: the published report's audit (chapters 7-9);
- :mod:`~labkit.display.explorer`: the explorer's slider labels, numbers and readouts (chapter 10; its page is
  :mod:`labkit.tools.explorer`);
- :mod:`~labkit.display.handin`: the hand-in report's title page and its table of files.

What the chapters, the command line and the rest of labkit use is a name of this package, so a
chapter writes ``display.number(...)``; each is imported from its module on first use
(``__all__`` lists exactly those: tests/test_layers.py checks that each is used). The types
these return (:class:`~labkit.display.tables.Table`, :class:`~labkit.display.figures.Figure`
...) and the helpers the modules share are names of their modules. Nothing here imports IPython or matplotlib (the
command line uses :func:`number` and :func:`values`).
"""

from labkit._lazy import lazy_package

# Each name is imported from its submodule on first use (labkit._lazy): the command line, which
# uses number and values, imports numbers and equations only.
lazy_package(__name__, {
    **dict.fromkeys(("and_list", "Format", "Number", "number", "same", "Text"), "numbers"),
    **dict.fromkeys(("Equation", "equations", "numbered", "together", "transfer_function", "values"), "equations"),
    **dict.fromkeys(("listing", "table"), "tables"),
    **dict.fromkeys(("figure",), "figures"),
    **dict.fromkeys(("counts_text", "span", "step_label", "step_table", "tally", "time_cell"), "steps"),
    **dict.fromkeys(("record_state", "record_table", "typed_numbers"), "checklist"),
    **dict.fromkeys(("changed_values", "commands", "files_table", "lab_file", "path", "scales"), "files"),
    **dict.fromkeys(("fit_table", "plant_choice_table", "plant_match_table", "plant_name", "zoh_terms"), "plant"),
    **dict.fromkeys(("complex_text", "demand_table", "locus_equations", "locus_values", "rig_error",
                     "rig_inputs_table"), "loops"),
    **dict.fromkeys(("arm_plant", "arm_table", "clip_table", "controller_equation", "design_table", "design_values",
                     "law_table", "pole_table", "pole_text", "run_check_table"), "runs"),
    **dict.fromkeys(("gap_table", "SHARE"), "virtual"),
    **dict.fromkeys(("only",), "stages"),
    **dict.fromkeys(("explorer_values",), "explorer"),
    **dict.fromkeys(("audit_table", "audit_values", "inputs_table", "lab_audit_table", "report_plant_note",
                     "routes_table"), "published"),
    **dict.fromkeys(("coefficient_names", "design_numbers", "REPORT_DPI", "report_files_table", "student_lines"), "handin"),
})

__all__ = [
    "and_list",
    "arm_plant",
    "arm_table",
    "audit_table",
    "audit_values",
    "changed_values",
    "clip_table",
    "coefficient_names",
    "commands",
    "complex_text",
    "controller_equation",
    "counts_text",
    "demand_table",
    "design_numbers",
    "design_table",
    "design_values",
    "Equation",
    "equations",
    "explorer_values",
    "figure",
    "files_table",
    "fit_table",
    "Format",
    "gap_table",
    "inputs_table",
    "lab_audit_table",
    "lab_file",
    "law_table",
    "listing",
    "locus_equations",
    "locus_values",
    "Number",
    "number",
    "numbered",
    "only",
    "path",
    "plant_choice_table",
    "plant_match_table",
    "plant_name",
    "pole_table",
    "pole_text",
    "record_state",
    "record_table",
    "REPORT_DPI",
    "report_files_table",
    "report_plant_note",
    "rig_error",
    "rig_inputs_table",
    "routes_table",
    "run_check_table",
    "same",
    "scales",
    "SHARE",
    "span",
    "step_label",
    "step_table",
    "student_lines",
    "table",
    "tally",
    "Text",
    "time_cell",
    "together",
    "transfer_function",
    "typed_numbers",
    "values",
    "zoh_terms",
]
