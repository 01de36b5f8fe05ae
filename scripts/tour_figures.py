"""Make the pictures of docs/tour.md: run the page's Python blocks (which save
result.png, compare.png, bode.png, disturbance.png) and take a screenshot of
`flexjoint app` in headless Chromium (app.png).  Writes docs/img/tour/*.png.

    .venv/bin/python scripts/tour_figures.py
"""

from __future__ import annotations

import os
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOUR = ROOT / "docs" / "tour.md"
OUT = ROOT / "docs" / "img" / "tour"


def python_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown text."""
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def run_blocks(folder: Path) -> list[Path]:
    """Run the tour's Python blocks in ``folder``; returns the PNG files they saved."""
    import matplotlib

    matplotlib.use("Agg")
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        ns: dict = {}
        for block in python_blocks(TOUR.read_text()):
            exec(compile(block, str(TOUR), "exec"), ns)
    finally:
        os.chdir(cwd)
    return sorted(folder.glob("*.png"))


def app_screenshot(path: Path, loop_path: Path | None = None) -> None:
    """Start `flexjoint app` on a free loopback port and save a screenshot of it (and,
    with ``loop_path``, one of its loop-view tab)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    exe = os.path.join(os.path.dirname(sys.executable), "flexjoint")
    with tempfile.TemporaryDirectory() as out:
        proc = subprocess.Popen(
            [exe, "app", "--port", "0", "--no-browser", "--out", out],
            stdout=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            line, deadline = "", time.monotonic() + 60
            assert proc.stdout is not None
            while "http://" not in line and time.monotonic() < deadline:
                if select.select([proc.stdout], [], [], 0.5)[0]:
                    line = proc.stdout.readline()
            url = line.split("serving ", 1)[1].split()[0]
            opts = Options()
            opts.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
            for arg in (
                "--headless=new",
                "--no-sandbox",
                "--disable-gpu",
                "--window-size=1150,1150",
            ):
                opts.add_argument(arg)
            driver = webdriver.Chrome(
                service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
                options=opts,
            )
            try:
                driver.set_page_load_timeout(30)
                driver.get(url)
                ready = (
                    "return !!(window.Bokeh && Bokeh.documents.length && Bokeh.documents[0]"
                    ".get_model_by_name('dob_src').data.theta_n.length > 0)"
                )
                deadline = time.monotonic() + 30
                while not driver.execute_script(ready) and time.monotonic() < deadline:
                    time.sleep(0.1)
                driver.save_screenshot(str(path))
                if loop_path is not None:
                    driver.execute_script(
                        "Bokeh.documents[0].get_model_by_name('views').active = 1"
                    )
                    time.sleep(2.0)  # the tab's figures paint
                    driver.save_screenshot(str(loop_path))
            finally:
                driver.quit()
        finally:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=20)


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for png in run_blocks(Path(tmp)):
            shutil.copy(png, OUT / png.name)
            print(f"wrote {OUT / png.name}")
    app_screenshot(OUT / "app.png", OUT / "app-loop.png")
    print(f"wrote {OUT / 'app.png'}, {OUT / 'app-loop.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
