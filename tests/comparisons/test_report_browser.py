"""The validation report as a reader sees it: opened in a headless Chromium at two window widths.

The browser is the system's Chromium (Debian's ``chromium``; `.ci/run` installs it when
missing), driven over the DevTools protocol by `browser.Chromium`; nothing is downloaded.
"""

import pytest
from browser import Chromium, check_page, find_browser
from matplotlib.image import imread

BROWSER = find_browser()
needs_browser = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium on PATH (chromium, chromium-browser, google-chrome): .ci/run installs it"
)
#: a wide desktop window and a narrow one (a laptop's half screen)
WIDTHS = (1400, 800)

#: a page with one fault of each kind the check looks for, beside a link that works
BROKEN_PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>broken</title></head><body>
<h2 id="there">a section</h2><a href="#there">works</a> <a href="#nowhere">goes nowhere</a>
<img src="missing.png" alt="missing"><div style="width:2000px">too wide</div>
<script>console.error("a console error")</script></body></html>"""


@pytest.fixture(scope="module")
def browser():
    with Chromium(BROWSER) as chromium:
        yield chromium


@pytest.mark.slow
@needs_browser
def test_the_check_finds_each_fault_a_reader_would_see(browser, tmp_path):
    page = tmp_path / "broken.html"
    page.write_text(BROKEN_PAGE)
    facts = check_page(browser, page, 800)
    problems = "\n".join(facts["problems"])
    assert "image missing.png did not load" in problems
    assert "link #nowhere has no target" in problems
    assert "#there" not in problems
    assert "a console error" in problems
    assert "px wide in a 800 px window" in problems


@pytest.mark.slow
@needs_browser
@pytest.mark.parametrize("width", WIDTHS)
def test_the_report_reads_in_a_browser(browser, quick_report, width, tmp_path):
    shot = tmp_path / f"report_{width}.png"
    facts = check_page(browser, quick_report.path, width, screenshot=shot)
    # every image loads, every internal link has its target, no console error, nothing wider than the window
    assert facts["problems"] == []
    charts = sorted(path.name for path in quick_report.path.parent.glob("*.png"))
    assert sorted(image["src"] for image in facts["images"]) == charts and len(charts) >= 9
    assert all(0 < image["shown"] <= width for image in facts["images"])
    # the contents link every section, the conclusions first
    sections = [heading["id"] for heading in facts["headings"]]
    assert sections[0] == "summary" and all(sections)
    linked = [link["href"][1:] for link in facts["links"]]
    assert set(sections) - {"summary", "contents"} <= set(linked)
    image = imread(shot)
    assert image.shape[1] == width and image.shape[0] > 5 * width
