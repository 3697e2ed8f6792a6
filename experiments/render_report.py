"""Screenshot of a report page in a real browser (headless Chromium, Debian package
``chromium``), to check how ``vhip-roa report`` looks.

    python -m experiments render-report reports/family/index.html -o results/reports/family.png
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path, help="the report's index.html")
    parser.add_argument("-o", "--output", type=Path, required=True, help="screenshot .png")
    parser.add_argument("--width", type=int, default=1280, help="window width [px] (1280)")
    parser.add_argument("--height", type=int, default=4200, help="window height [px] (4200)")
    args = parser.parse_args(argv)
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        print("chromium not found: apt-get install chromium", file=sys.stderr)
        return 2
    if not args.page.exists():
        print(f"{args.page} does not exist: run vhip-roa report first", file=sys.stderr)
        return 2
    args.output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        command = [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={args.width},{args.height}",
            f"--screenshot={args.output.resolve()}",
            args.page.resolve().as_uri(),
        ]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    if done.returncode != 0 or not args.output.exists():
        print(done.stderr.strip()[-2000:], file=sys.stderr)
        return 1
    print(f"wrote {args.output}")
    return 0
