"""``vhip-roa report``'s page opened in a real browser: headless Chromium.

The driver is Selenium (PyPI ``selenium``, in the test extra) with Debian's
``chromium-driver``, not Playwright pointed at the system Chromium:

- ``chromedriver`` is built from the same Debian source package as ``chromium``, so apt
  installs and upgrades the two at one version. Playwright drives Chromium over its own
  pinned protocol revision and supports only the build it downloads itself, a download that
  CI cannot make (no network but the package registries); a Debian security upgrade of
  Chromium could break it, and nothing would pin the two together.
- Smaller, as measured here: selenium and its dependencies are 44 MB installed (7 s of pip)
  and chromium-driver a 25 MB binary (4 s of apt); Playwright is 171 MB (4 s of pip), a
  bundled Node.js runtime included. Chromium itself, needed by both, is about 600 MB and
  75 s of apt on a machine without it.
- Both paths are given to Selenium, so Selenium Manager (which downloads drivers) never
  runs: nothing is fetched at test time.

The page of a small report (two 5 x 5 Fig 6 planes, ``lip`` and ``clipped``, the second on
the Moon) is checked as a reader's browser shows it: every image loaded (natural width > 0),
every internal link resolves, no error in the console, and the tables are there with their
rows, the controller pairs' table included. ``experiments/render_report.py`` holds the
browser and the checks, and takes the committed screenshots with them.

Without Chromium, chromedriver or selenium the test fails with one line saying what to
install; it never skips.
"""

import contextlib

import pytest
from helpers import config_text

from experiments import render_report
from vhip_jax.cli import main
from vhip_jax.workflows import report_page

CONTROLLERS = ("lip", "clipped")
#: Two sweeps of one 5 x 5 grid, differing in g: the reference's pairs, the Moon's
#: transitions and pairs, the overlays, each table of the page.
GRID = {"x0": (-0.5, 0.5, 5), "xd0": (-1.5, 1.5, 5)}
SWEEPS = {"earth": 9.8, "moon": 1.62}
#: The pairs of one sweep's controllers, in the report's order.
PAIRS = [("lip", "clipped")]

#: What the rendered page holds: the tables with their header cells and body rows.
TABLES = """
return [...document.querySelectorAll('table')].map(t => ({
  headers: [...t.querySelectorAll('thead th')].map(th => th.innerText.trim()),
  rows: [...t.querySelectorAll('tbody tr')].map(tr =>
    [...tr.querySelectorAll('td')].map(td => td.innerText.trim())),
  width: t.getBoundingClientRect().width, height: t.getBoundingClientRect().height,
  heading: (() => { let e = t.previousElementSibling;
                    while (e && !/^H[23]$/.test(e.tagName)) e = e.previousElementSibling;
                    return e ? e.innerText.trim() : null; })(),
}));
"""


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium under Selenium, or why there is none (``started`` fails on it)."""
    with contextlib.ExitStack() as stack:
        try:
            yield stack.enter_context(render_report.chromium())
        except render_report.BrowserMissing as missing:
            yield missing


def started(browser):
    """The browser, or the test fails in one line saying what to install (never a skip)."""
    if isinstance(browser, render_report.BrowserMissing):
        pytest.fail(f"no browser for the report's page: {browser}", pytrace=False)
    return browser


def small_report(folder):
    """``vhip-roa report`` over the two sweeps; returns its index.html."""
    sources = []
    for name, g in SWEEPS.items():
        path = folder / f"{name}.toml"
        path.write_text(config_text(CONTROLLERS, grid=GRID, g=g))
        sources.append(str(path))
    assert main(["report", *sources, "-o", str(folder / "report"), "-q"]) == 0
    return folder / "report" / "index.html"


def test_report_page_in_chromium(browser, tmp_path):
    browser = started(browser)
    report = small_report(tmp_path)
    assert render_report.page_problems(browser, report) == []
    # Every figure of the page is an image that loaded (page_problems), and there are some.
    images = browser.execute_script(
        "return [...document.images].map(i => [i.getAttribute('src'), i.naturalWidth,"
        " i.getBoundingClientRect().width])"
    )
    files = {src for src, _, _ in images}
    assert {f"overlay_{name}.png" for name in CONTROLLERS} <= files
    assert "transitions_moon.png" in files
    assert {f"pair_{sweep}_{a}_{b}.png" for sweep in SWEEPS for a, b in PAIRS} <= files
    assert all(natural > 0 and shown > 0 for _, natural, shown in images), images
    # The tables: the sweeps', the controller pairs', one per sweep against its closed forms.
    tables = browser.execute_script(TABLES)
    assert len(tables) == 2 + len(SWEEPS)
    cross, pairs, *members = tables
    assert cross["heading"] == "Sweeps compared with each other"
    assert cross["headers"] == [title for _, title in report_page.CROSS_COLUMNS]
    assert sorted(row[:3] for row in cross["rows"]) == sorted(
        [sweep, "reference" if sweep == "earth" else "g = 1.62", name]
        for sweep in SWEEPS
        for name in CONTROLLERS
    )
    assert pairs["heading"] == "Controllers compared with each other"
    assert pairs["headers"] == [title for _, title in report_page.PAIR_COLUMNS]
    assert [row[0] for row in pairs["rows"]] == [s for s in SWEEPS for _ in PAIRS]
    assert all(row[2:4] == ["lip", "clipped"] and row[5] == "25" for row in pairs["rows"])
    for member, sweep in zip(members, SWEEPS):
        assert member["heading"].startswith(sweep)
        assert member["headers"] == list(report_page.MEMBER_COLUMNS)
        assert sorted(row[0] for row in member["rows"]) == sorted(CONTROLLERS)
    assert all(table["width"] > 0 and table["height"] > 0 for table in tables)


def test_the_checks_find_what_is_broken(browser, tmp_path):
    """The checks are not vacuous: a missing image, a link to a missing anchor or file, an
    image from a server and a console error are each reported."""
    browser = started(browser)
    page = tmp_path / "index.html"
    page.write_text(
        "<!doctype html><html lang=en><head><meta charset=utf-8><title>t</title></head><body>"
        "<h1 id=top>t</h1><a href='#top'>ok</a><a href='#nowhere'>anchor</a>"
        "<a href='gone.html'>file</a><img src='missing.png' alt=x>"
        "<img src='http://127.0.0.1:9/x.png' alt=y>"
        "<script>console.error('broken on purpose')</script></body></html>"
    )
    problems = "\n".join(render_report.page_problems(browser, page))
    assert "image not loaded: missing.png" in problems
    assert "missing anchor: <a href='#nowhere'>" in problems
    assert "missing file: <a href='gone.html'>" in problems
    assert "loads from outside the page's files: <img src='http://127.0.0.1:9/x.png'>" in problems
    assert "broken on purpose" in problems
    assert "#top" not in problems
