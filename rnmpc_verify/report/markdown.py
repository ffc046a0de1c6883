"""Markdown rendering of a :class:`~rnmpc_verify.report.build.Report` (layout only).

The template is ``templates/report.md.j2``; every string it shows was formatted by ``build``.
"""

from __future__ import annotations

from functools import lru_cache

import jinja2

from .entries import Report

__all__ = ["render_markdown"]


def _cell(text: object) -> str:
    """Text safe inside a Markdown table cell: no pipes, no line breaks."""
    return str(text).replace("|", "\\|").replace("\n", " ")


@lru_cache(maxsize=1)
def _env() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("rnmpc_verify.report", "templates"),
        autoescape=False,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    env.filters["cell"] = _cell
    env.filters["capitalize_first"] = lambda s: str(s)[:1].upper() + str(s)[1:]
    return env


def render_markdown(report: Report) -> str:
    return _env().get_template("report.md.j2").render(r=report)
