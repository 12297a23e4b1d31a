"""Headless Chromium for the browser tests (the replay page, the built docs).

Debian's Chromium and chromedriver (``.ci/run`` installs them when it runs as
root), driven by Selenium with an explicit driver, so Selenium Manager (which
would download one) never runs.  One place for the launch flags and the
request log, shared by ``tests/plotting/test_replay_html.py`` and
``tests/test_docs_browser.py``.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"

#: The flags every test browser starts with (as root, no first-run or background traffic).
FLAGS = (
    "--headless",
    "--no-sandbox",  # as root
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None."""
    for exe in (CHROMIUM, CHROMEDRIVER):
        if shutil.which(exe) is None:
            return (
                f"{exe} is missing (Debian: apt-get install chromium chromium-driver; "
                ".ci/run installs them when it runs as root)"
            )
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install '.[test]')"
    return None


def chromium(
    profile: Path, extra: Sequence[str] = (), page_load_timeout: float = 30
) -> Iterator[Any]:
    """A headless Chromium driver (a generator for a fixture: yields it, quits after);
    skips the test, with the reason, where the browser cannot run."""
    why = browser_missing()
    if why:
        pytest.skip(why)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (*FLAGS, *extra, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(page_load_timeout)
    yield driver
    driver.quit()


def open_page(driver: Any, page: Path) -> list[str]:
    """Load ``page``; the URLs the browser requested while loading it."""
    driver.get_log("performance")  # drain what the blank start page did
    driver.get_log("browser")
    driver.get(page.resolve().as_uri())
    return requested(driver)


def requested(driver: Any) -> list[str]:
    """The URLs requested since the performance log was last read."""
    messages = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
    # Requests made by the browser's own chrome:// pages are not the page's: its start page
    # (chrome://new-tab-page-third-party/) may still be loading when the log was drained, and
    # it requests chrome:// resources and a data: image (both seen in CI runs under load:
    # chrome://resources/images/icon_clear_old.svg, then data:image/gif;base64,R0lGOD...).
    # Each request names the document that made it (documentURL); a file:// page can
    # request neither, so dropping them hides nothing the page loads.
    return [
        m["params"]["request"]["url"]
        for m in messages
        if m["method"] == "Network.requestWillBeSent" and not _browser_own(m["params"])
    ]


def _browser_own(params: dict[str, Any]) -> bool:
    """Whether a request is for, or made by, one of the browser's own chrome:// pages."""
    urls = (params["request"]["url"], params.get("documentURL") or "")
    return any(url.startswith("chrome://") for url in urls)
