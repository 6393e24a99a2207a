"""``report.pdf``: report.html itself, laid out on A4 pages by WeasyPrint (CSS paged media).

One source for both: the print style sheet of the template sets one page size, page numbers ("page n of N"), a
contents page whose entries carry their page numbers (``target-counter``), figure numbers and captions, table
headers repeated across page breaks and rows never split; tables wrap their cells instead of overprinting.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from toolkit.atomic import atomic_path
from toolkit.errors import ToolkitError
from toolkit.report.content import StudyReport
from toolkit.report.html import render_html


class PdfEngineMissingError(ToolkitError):
    """WeasyPrint's system libraries (Pango) are not installed: report.pdf cannot be laid out here."""


def engine(path: Path | str = "report.pdf") -> Any:
    """The WeasyPrint module (loading it takes half a second: the study loads it with the figures, before its Monte
    Carlo)."""
    try:
        import weasyprint  # loads the system's Pango through cffi: an OSError where it is missing
    except (OSError, ImportError) as exc:
        raise PdfEngineMissingError(f"{path}: report.pdf needs the system libraries of WeasyPrint (Pango >= 1.44; "
                                    f"Debian: apt-get install libpango-1.0-0 libpangoft2-1.0-0): {exc}") from None
    return weasyprint


def write_pdf(rep: StudyReport, path: Path, figs: dict[str, Any] | None = None, html: str | None = None) -> Path:
    """Render the report's HTML (``html``, or rendered here from ``rep`` and ``figs``) to ``path``."""
    weasyprint = engine(path)
    source = render_html(rep, figs) if html is None else html
    logging.getLogger("weasyprint").setLevel(logging.ERROR)  # its CSS warnings are about screen-only rules
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    doc = weasyprint.HTML(string=source, base_url=str(Path(path).resolve().parent)).render()
    with atomic_path(path) as tmp:
        doc.write_pdf(tmp)
    return path

