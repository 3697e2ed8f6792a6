"""Screenshots of report pages in headless Chromium, each page checked as it loads.

The browser is Debian's ``chromium``, driven by Selenium through Debian's ``chromium-driver``:
the same browser, driver and checks as ``tests/test_report_browser.py``.

    python -m experiments render-report results/reports/{family,limits}/index.html

writes the whole page of each, 1280 px wide, as ``FOLDER_screenshot.png`` beside the
report's folder (``results/reports/family_screenshot.png`` ...); ``-o FILE.png`` names the
file of a single page. Each page is checked first (every image loaded, every internal link
resolves, no console error, nothing loaded from outside); a problem is printed and the exit
status is 1, the screenshot written all the same.
"""

import argparse
import contextlib
import shutil
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

#: What to install when the browser, its driver or Selenium is missing (one line).
INSTALL = 'apt-get install chromium chromium-driver; pip install -e ".[test]" (selenium)'

#: The browser's window [px]: the report's layout is at most 1180 px wide plus margins.
WIDTH, HEIGHT = 1280, 900


class BrowserMissing(RuntimeError):
    """Chromium, chromedriver or Selenium is not installed; the message says what to install."""


def browser_paths() -> tuple[str, str]:
    """The paths of Chromium and of its chromedriver (Debian: /usr/bin/chromium and
    /usr/bin/chromedriver, both from the chromium source package, so of one version)."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    missing = [name for name, path in (("chromium", browser), ("chromedriver", driver)) if not path]
    if missing:
        raise BrowserMissing(f"{' and '.join(missing)} not found: {INSTALL}")
    return browser, driver


@contextlib.contextmanager
def chromium(width: int = WIDTH, height: int = HEIGHT):
    """A headless Chromium under Selenium, its browser console logged; quits at the end.

    Both paths are given, so Selenium Manager (which would download a driver) never runs:
    nothing is fetched from outside.
    """
    browser, driver_path = browser_paths()
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise BrowserMissing(f"selenium not installed: {INSTALL}") from None
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for argument in (
        "--headless",
        "--no-sandbox",  # CI runs as root
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--window-size={width},{height}",
    ):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()


#: Every element that names a file or an anchor, with where it points (resolved by the
#: browser against the page) and what the page holds for it.
_REFERENCES = """
const found = [];
for (const e of document.querySelectorAll('[href], [src]')) {
  const attribute = e.hasAttribute('href') ? 'href' : 'src';
  found.push({tag: e.tagName.toLowerCase(), attribute: attribute,
              value: e.getAttribute(attribute), url: e[attribute] || ''});
}
const ids = [...document.querySelectorAll('[id]')].map(e => e.id)
  .concat([...document.querySelectorAll('a[name]')].map(e => e.name));
const images = [...document.images].map(i => ({src: i.getAttribute('src'),
  complete: i.complete, width: i.naturalWidth, height: i.naturalHeight}));
return {references: found, ids: ids, images: images, ready: document.readyState};
"""


def page_problems(driver, page: Path) -> list[str]:
    """Open ``page`` (an HTML file) and return what is wrong with it, one line each: an image
    that did not load (natural width 0), an internal link (``#anchor`` or a relative file)
    that resolves to nothing, an image, script or style loaded from a server (the page is
    self-contained), an error in the browser console. An empty list: nothing."""
    page = Path(page).resolve()
    driver.get(page.as_uri())  # returns after the load event: the images are in
    found = driver.execute_script(_REFERENCES)
    problems = []
    if found["ready"] != "complete":
        problems.append(f"page not loaded: readyState {found['ready']}")
    for image in found["images"]:
        if not image["complete"] or image["width"] <= 0:
            problems.append(f"image not loaded: {image['src']}")
    ids = set(found["ids"])
    for reference in found["references"]:
        value, url = reference["value"], urlsplit(reference["url"])
        where = f"<{reference['tag']} {reference['attribute']}={value!r}>"
        if value.startswith("#"):
            if unquote(value[1:]) not in ids:
                problems.append(f"link to a missing anchor: {where}")
        elif url.scheme in ("http", "https", "ftp", "ws", "wss"):
            if reference["tag"] != "a":  # an outside link is the reader's choice to follow
                problems.append(f"loads from outside the page's files: {where}")
        elif url.scheme == "file":
            target = Path(unquote(url.path))
            if not target.exists():
                problems.append(f"link to a missing file: {where}")
            elif url.fragment and target == page and unquote(url.fragment) not in ids:
                problems.append(f"link to a missing anchor: {where}")
    for entry in driver.get_log("browser"):
        if entry["level"] == "SEVERE":
            problems.append(f"console error: {entry['message']}")
    return problems


def screenshot(driver, page: Path, output: Path, width: int = WIDTH) -> tuple[int, int]:
    """Write the whole of ``page``, ``width`` px wide, as a PNG; returns its size [px]."""
    driver.get(Path(page).resolve().as_uri())
    metrics = {"width": width, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False}
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
    height = driver.execute_script("return document.documentElement.scrollHeight")
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {**metrics, "height": height})
    output.parent.mkdir(parents=True, exist_ok=True)
    if not driver.save_screenshot(str(output)):
        raise RuntimeError(f"no screenshot of {page}")
    return width, height


def default_output(page: Path) -> Path:
    """``reports/family/index.html`` -> ``reports/family_screenshot.png``."""
    folder = Path(page).resolve().parent
    return folder.parent / f"{folder.name}_screenshot.png"


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("pages", type=Path, nargs="+", metavar="PAGE", help="a report's index.html")
    parser.add_argument(
        "-o", "--output", type=Path, help="screenshot .png (one page only; default beside it)"
    )
    parser.add_argument("--width", type=int, default=WIDTH, help=f"page width [px] ({WIDTH})")
    args = parser.parse_args(argv)
    if args.output and len(args.pages) > 1:
        parser.error("-o names the screenshot of one page; give one PAGE or none")
    for page in args.pages:
        if not page.is_file():
            print(f"{page} does not exist: run vhip-roa report first", file=sys.stderr)
            return 2
    status = 0
    try:
        with chromium(args.width) as driver:
            for page in args.pages:
                problems = page_problems(driver, page)
                for problem in problems:
                    print(f"{page}: {problem}", file=sys.stderr)
                status = status or (1 if problems else 0)
                output = args.output or default_output(page)
                width, height = screenshot(driver, page, output, args.width)
                print(f"wrote {output} ({width} x {height} px)")
    except BrowserMissing as missing:
        print(missing, file=sys.stderr)
        return 2
    return status
