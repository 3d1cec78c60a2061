"""The report's pages: one main page a person reads in ten minutes, the detail a click away.

``OUT/report.md`` (and ``.html``) is the main page: the verdict, the summary
and findings tables, and a link to every other page. Every other page sits
beside it in ``OUT/`` (so the run folders' figures are linked by the same
relative paths from every page):

* ``study-<scenario>.md``: one per study (what ran, the gains it used by
  name, its per-segment table, the variants compared, its findings with their
  criteria, its figures and replay);
* ``gains.md``: each distinct gain set and its loop analysis, printed once;
* ``beyond-<topic>.md``: one per committed sweep section (read, not run).

Each page is written as Markdown and as self-contained HTML with its own
table of contents; links between pages (``[text](page:STEM#Heading)``,
:mod:`~shipcrane_drake.report.document`) point at the same rendering.
"""

from __future__ import annotations

from pathlib import Path

from shipcrane_drake.files import write_text
from shipcrane_drake.report.document import Document

MAIN_PAGE = "report"
GAINS_PAGE = "gains"


def study_page(scenario_name: str) -> str:
    """The page stem of a study."""
    return f"study-{scenario_name}"


def new_page(title: str) -> Document:
    """A sub-page: its title, a link back to the main page, and its contents."""
    doc = Document()
    doc.heading(1, title)
    doc.para(f"Part of the [reproduction report](page:{MAIN_PAGE}).")
    doc.toc()
    return doc


def write_page(out_dir: Path, stem: str, doc: Document, title: str) -> list[Path]:
    """Writes ``OUT/STEM.md`` and ``OUT/STEM.html``; returns both paths."""
    out_dir = Path(out_dir)
    md, page = out_dir / f"{stem}.md", out_dir / f"{stem}.html"
    write_text(md, doc.markdown())
    write_text(page, doc.html(title))
    return [md, page]
