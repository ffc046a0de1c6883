"""HTML rendering of a :class:`~rnmpc_verify.report.build.Report`: one self-contained file.

Layout only (``templates/report.html.j2``, inline CSS, no scripts, nothing loaded from the
network). Figures are embedded as base64 PNG when their bytes are given, else referenced by
their relative path. Formulas are presentation MathML (browsers lay it out natively), passed
through :func:`~rnmpc_verify.report.formulas.safe_mathml`; where none is available the LaTeX
source is shown as code.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping
from functools import lru_cache

import jinja2
from markupsafe import Markup, escape

from .entries import Report
from .formulas import safe_mathml
from .sections import anchor

__all__ = ["render_html"]


def _breakable(text: str) -> Markup:
    """An identifier that may break after its dots and underscores only (never mid-word)."""
    return Markup(str(escape(text)).replace(".", ".<wbr>").replace("_", "_<wbr>"))


@lru_cache(maxsize=1)
def _env() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("rnmpc_verify.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["anchor"] = anchor
    env.filters["mathml"] = safe_mathml
    env.filters["capitalize_first"] = lambda s: str(s)[:1].upper() + str(s)[1:]
    env.filters["breakable"] = _breakable
    return env


def render_html(report: Report, figures: Mapping[str, bytes] | None = None) -> str:
    """The report as HTML; ``figures`` maps a figure's path to its PNG bytes, to embed it."""
    figures = figures or {}

    def figure_src(path: str) -> str:
        data = figures.get(path)
        if data is None:
            return path
        return "data:image/png;base64," + base64.b64encode(data).decode("ascii")

    return _env().get_template("report.html.j2").render(r=report, figure_src=figure_src)
