"""``report.html`` in a real browser: headless Chromium at 1400 px and 420 px.

The report is written by ``rnmpc-verify report`` (solvers replaced by the session's results, see
``conftest.py``) and opened, unmodified, in an iframe of the given width inside a small probe
page (an iframe gives a true viewport of any width; a headless window has a minimum width). The
probe's script reads the laid-out page and prints its findings into the DOM, which Chromium
dumps (``--dump-dom``). Asserted: no horizontal overflow of the page, every image decoded, every
internal link resolves, every formula is MathML that the browser lays out (non-zero width), the
summary's verdict columns on screen (at 420 px one column per reading, margins and why folded
into the cells, no sideways scroll), a card the readings share shown once, a badge on every
step of the proof tables, fractions set at their formula's size (display style, not a script's
0.71), every formula wider than its box scrolling inside it with edge shadows that say so, and
the closed-loop figure's caption naming its zoomed closest approaches, inputs, heave and solve
time panels.
"""

from __future__ import annotations

import html
import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from rnmpc_verify.cli import main

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Chromium is not installed (Debian package chromium; .ci/run installs it)"
)

PROBE = """<!DOCTYPE html><html><head><meta charset="utf-8"></head><body style="margin:0">
<iframe id="f" src="%(src)s" style="width:%(w)dpx;height:900px;border:0"></iframe>
<pre id="probe-result">pending</pre>
<script>
document.getElementById('f').addEventListener('load', () => {
  const w = document.getElementById('f').contentWindow, d = w.document, de = d.documentElement;
  const visible = e => e.closest('details:not([open])') === null;
  const r = {
    viewport: w.innerWidth, scrollWidth: de.scrollWidth, clientWidth: de.clientWidth,
    bodyScrollWidth: d.body.scrollWidth,
    images: [...d.images].map(i => ({complete: i.complete, width: i.naturalWidth,
                                      shown: i.getBoundingClientRect().width,
                                      right: i.getBoundingClientRect().right,
                                      caption: !!(i.closest('figure') || {querySelector: () => null})
                                               .querySelector('figcaption')})),
    links: [...d.querySelectorAll('a[href^="#"]')].map(a => a.getAttribute('href').slice(1)),
    missing: [...d.querySelectorAll('a[href^="#"]')].map(a => a.getAttribute('href').slice(1))
             .filter(id => !d.getElementById(id)),
    formulas: d.querySelectorAll('.formula').length,
    formulasWithoutMath: [...d.querySelectorAll('.formula')].filter(f => !f.querySelector('math'))
                         .map(f => f.textContent.slice(0, 80)),
    math: d.querySelectorAll('math').length,
    mathUnrendered: [...d.querySelectorAll('math')].filter(visible)
                    .filter(m => m.getBoundingClientRect().width === 0).length,
    mathVisible: [...d.querySelectorAll('math')].filter(visible).length,
    // a fraction's terms against its formula's text size (script-level fractions shrink by 0.71)
    fractions: [...d.querySelectorAll('mfrac')].filter(visible)
               .filter(f => !f.parentElement.closest('mfrac, msup, msub, msubsup, munder, mover, munderover'))
               .map(f => [...f.children].map(c => parseFloat(w.getComputedStyle(c).fontSize) /
                                                  parseFloat(w.getComputedStyle(f.closest('math')).fontSize)))
               .map(rs => Math.min(...rs)),
    // a formula wider than its box scrolls inside it, with an edge shadow that says so
    formulasClipped: [...d.querySelectorAll('.formula')].filter(visible)
                     .filter(f => f.scrollWidth > f.clientWidth + 1)
                     .map(f => ({overflow: w.getComputedStyle(f).overflowX,
                                 hint: (w.getComputedStyle(f).backgroundImage
                                        .match(/gradient/g) || []).length,
                                 text: f.textContent.slice(0, 60)})),
    summaryRight: d.querySelector('table.summary').getBoundingClientRect().right,
    summaryOverflow: (b => b.scrollWidth - b.clientWidth)(d.querySelector('table.summary').parentElement),
    verdictCells: [...d.querySelectorAll('table.summary tr:nth-child(2) td.verdict')]
                  .filter(td => w.getComputedStyle(td).display !== 'none')
                  .map(td => td.getBoundingClientRect().right),
    marginCells: [...d.querySelectorAll('table.summary tr:nth-child(2) td.margin')]
                 .filter(td => w.getComputedStyle(td).display !== 'none').length,
    narrowWhy: [...d.querySelectorAll('table.summary .narrow-why')]
               .filter(x => w.getComputedStyle(x).display !== 'none').length,
    summaryRows: d.querySelectorAll('table.summary tr').length - 2,
    readings: d.querySelectorAll('table.summary tr:first-child th.verdict').length,
    cards: [...d.querySelectorAll('section.cond')].map(s => ({
      sides: s.querySelectorAll('.side').length,
      both: [...s.querySelectorAll('.side h4')].some(h => /^(both readings|all \\d+ readings)/.test(h.textContent))})),
    margins: [...d.querySelectorAll('table.summary td.margin')].map(td => td.textContent.trim())
             .filter(t => t && t !== '-'),
    captions: [...d.querySelectorAll('figure figcaption')].map(c => c.textContent),
    proofRows: d.querySelectorAll('#proofs tbody tr').length,
    proofBadges: d.querySelectorAll('#proofs tbody tr td .v').length,
    height: de.scrollHeight,
  };
  document.getElementById('probe-result').textContent = JSON.stringify(r);
});
</script></body></html>"""


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory, results) -> Path:  # noqa: ANN001
    from rnmpc_verify.report import build

    d = tmp_path_factory.mktemp("browser") / "rep"
    real = build.gather
    build.gather = lambda design, **kw: results  # the session's results, no solver re-run
    try:
        code = main(["report", "-o", str(d)], out=io.StringIO(), err=io.StringIO())
    finally:
        build.gather = real
    assert code == 0
    return d


@pytest.fixture(scope="module")
def three_readings(report_dir: Path) -> str:
    """The same report with a third reading (a copy of the structural one, named "sampled"):
    the layout takes any number of readings. Written beside report.html, so its figures load."""
    from rnmpc_verify.report.html import render_html
    from rnmpc_verify.report.sections import build_document

    doc = json.loads((report_dir / "report.json").read_text(encoding="utf-8"))
    chk = doc["checklist"]
    chk["readings"] = [*chk["readings"], "sampled"]
    for c in chk["conditions"]:
        if "structural" in c["readings"]:
            c["readings"]["sampled"] = c["readings"]["structural"]
    for per in doc["formulas"].values():
        if "structural" in per:
            per["sampled"] = per["structural"]
    page = render_html(build_document(doc))
    # the sections the writer appends (proofs, ...) as report.html has them
    written = (report_dir / "report.html").read_text(encoding="utf-8")
    tail = written[written.index('<section id="proofs">') : written.rindex("</body>")]
    page = page.replace("</body>", tail + "</body>", 1)
    (report_dir / "report3.html").write_text(page, encoding="utf-8")
    return "report3.html"


def _probe(report_dir: Path, width: int, src: str = "report.html") -> dict:
    (report_dir / f"probe{width}.html").write_text(PROBE % {"w": width, "src": src}, encoding="utf-8")
    proc = subprocess.run(
        [
            CHROMIUM,
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--allow-file-access-from-files",
            f"--window-size={width + 100},1000",
            "--virtual-time-budget=5000",
            "--dump-dom",
            (report_dir / f"probe{width}.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    m = re.search(r'<pre id="probe-result">([^<]*)</pre>', proc.stdout)
    assert m and m.group(1) != "pending", f"the probe did not run: {proc.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


@pytest.mark.parametrize("readings", [2, 3])
@pytest.mark.parametrize("width", [1400, 420])
def test_report_in_chromium(report_dir: Path, three_readings: str, width: int, readings: int) -> None:
    r = _probe(report_dir, width, "report.html" if readings == 2 else three_readings)
    assert r["viewport"] == width
    # no horizontal overflow of the page: wide tables scroll inside their own box
    assert r["scrollWidth"] <= r["clientWidth"], r
    assert r["bodyScrollWidth"] <= r["clientWidth"], r
    # every image decoded
    assert r["images"] and all(i["complete"] and i["width"] > 0 for i in r["images"]), r["images"]
    # every figure fits the width (scaled down, never cropped or scrolled) and has its caption
    assert all(0 < i["shown"] and i["right"] <= width and i["caption"] for i in r["images"]), r["images"]
    # the closed-loop figure: the overview beside a zoom on each closest approach, the inputs, the
    # heave and the solve time against their bounds (its panels and legends: test_plots.py)
    cap = next((c for c in r["captions"] if "closest approach" in c), "")
    for panel in ("equal axes", "against d_min", "inputs u and q", "heave w(t)", "solve time against dt"):
        assert panel in cap, (panel, r["captions"])
    # every internal link resolves (summary -> cards, depends-on, what a fix breaks)
    assert len(r["links"]) >= 13 and r["missing"] == [], r["missing"]
    # MathML where formulas are, laid out by the browser
    assert r["formulas"] > 0 and r["formulasWithoutMath"] == [], r["formulasWithoutMath"]
    assert r["math"] >= r["formulas"] and r["mathVisible"] > 0 and r["mathUnrendered"] == 0, r
    # a fraction is set at its formula's size, not shrunk to a script's
    assert r["fractions"] and min(r["fractions"]) >= 0.95, r["fractions"]
    # a formula cut at the box's edge says so: it scrolls, and the edge shadows show there is more
    assert all(f["overflow"] in ("auto", "scroll") and f["hint"] >= 2 for f in r["formulasClipped"]), r[
        "formulasClipped"
    ]
    if width == 420:
        assert r["formulasClipped"], "no formula is wider than a phone: the hint is not exercised"
    # the summary: every verdict column on screen, never a sideways scroll at 420 px; there the
    # margin sits in the verdict cell and the why under the condition, one column per reading
    assert r["readings"] == readings and len(r["verdictCells"]) == r["readings"], r
    assert max(r["verdictCells"]) <= r["viewport"] and r["summaryRight"] <= r["viewport"], r
    if width == 420:
        assert r["summaryOverflow"] <= 0 and r["marginCells"] == 0, r
        assert r["narrowWhy"] == r["summaryRows"] > 0, r
    else:
        assert r["marginCells"] == r["readings"] and r["narrowWhy"] == 0, r
    # a card the readings share is shown once ("both readings", "all 3 readings"), any other
    # with one side per reading
    assert r["cards"] and all(c["sides"] == (1 if c["both"] else readings) for c in r["cards"]), r["cards"]
    assert any(c["both"] for c in r["cards"]), r["cards"]
    # every margin in the summary has its unit (at 1400 px, where the margin column shows)
    if width == 1400:
        unit = re.compile(
            r"[-+]?[0-9][0-9.e+-]*\]? (m|rad|steps|s|deg/s|\(dimensionless\)|state-norm units|mixed units)(?!\w)"
        )
        assert r["margins"] and all(unit.search(m) for m in r["margins"]), r["margins"]
    # every step of the proof tables carries a verdict badge
    assert r["proofRows"] > 0 and r["proofBadges"] == r["proofRows"], r
