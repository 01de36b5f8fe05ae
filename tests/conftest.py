"""The ``browser`` fixture of the browser tests: a real headless Chromium driven by
Selenium through Debian's chromium-driver (helpers in tests/fj_browser.py)."""

from __future__ import annotations

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # fj_browser

from fj_browser import CHROMEDRIVER, CHROMIUM  # noqa: E402


@pytest.fixture
def browser(tmp_path):
    """A headless Chromium (Selenium), 1280x1400, quit after the test."""
    if os.environ.get("FLEXJOINT_NO_BROWSER") == "1":
        pytest.skip("FLEXJOINT_NO_BROWSER=1")
    for exe in (CHROMIUM, CHROMEDRIVER):
        assert os.path.exists(exe), (
            f"{exe} missing: run scripts/setup.sh (Debian chromium, chromium-driver)"
        )
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1280,1400",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        "--no-first-run",
        "--disable-extensions",
    ):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(30)
    driver.set_script_timeout(10)
    try:
        yield driver
    finally:
        driver.quit()
