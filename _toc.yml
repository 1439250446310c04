# The chapters, in reading order. Each one is a notebook in book/ that computes what it shows.
format: jb-book
root: book/00_intro
parts:
- caption: Chapters
  numbered: true
  chapters:
  - file: book/01_curve_fit
  - file: book/02_discretisation
  - file: book/03_ragazzini
  - file: book/04_root_locus
  - file: book/05_block_diagram
  - file: book/06_part_a
  - file: book/07_part_b
  - file: book/08_audit
  - file: book/09_your_lab
  - file: book/10_explore
  - file: book/11_checklist
# The student's own report: a document to hand in, numbered on its own ("1 Introduction",
# "Fig. 1"), not as a chapter of the book (book/_ext/handin.py; `make pdf` prints it).
- caption: Your report
  numbered: false
  chapters:
  - file: book/12_report
