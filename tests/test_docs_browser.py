"""The built documentation in a real browser, with no network.

The quick build of ``tests/test_docs.py`` (one build per session) is opened in
headless Chromium (Debian's, through its chromedriver, by Selenium: the harness
of ``tests/plotting/test_replay_html.py``) from ``file://``. For a few pages (the
index, a guide page with equations, an API page with math in its docstrings):

* the browser requested nothing but ``file://`` URLs (its performance log),
  and the page's resource timing entries are all ``file://``;
* MathJax typeset the page: no raw TeX delimiter ``\\(`` or ``\\[`` is left in
  the rendered text, and ``mjx-container`` elements are there;
* the console logged no error.

The browser is also told to refuse every host (``--host-resolver-rules``), so
a request that escaped the check would fail rather than reach the network.
Skipped, with the reason, where Chromium, chromedriver or Selenium is missing.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "plotting"))
from test_docs import quick_site  # noqa: E402
from test_replay_html import CHROMEDRIVER, CHROMIUM, _browser_missing, _open  # noqa: E402

#: Pages opened: path in the site -> how many typeset formulas it has at least.
PAGES = {
    "index.html": 0,
    "guide/coverage.html": 5,
    "api/generated/mpsensor.bounds.n_min.html": 1,
    "reference/scenario.html": 0,
}
#: URLs that do not leave the machine (``chrome://``: the browser's own start page,
#: whose requests the performance log may still show on the first page).
LOCAL = ("file://", "data:", "blob:", "chrome://", "about:")
#: How long MathJax may take to typeset a page on a loaded machine, s.
TYPESET_TIMEOUT = 60.0


@pytest.fixture(scope="module")
def offline_browser(tmp_path_factory):
    """Headless Chromium that cannot resolve any host name."""
    why = _browser_missing()
    if why:
        pytest.skip(why)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    profile = tmp_path_factory.mktemp("chromium-profile")
    for flag in (
        "--headless",
        "--no-sandbox",  # as root
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--host-resolver-rules=MAP * ~NOTFOUND",  # the network blocked
        f"--user-data-dir={profile}",
    ):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _typeset(driver) -> None:
    """Wait until MathJax has typeset the page (its startup promise resolved)."""
    script = (
        "const done = arguments[arguments.length - 1];"
        "if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) { done('none'); }"
        "else { MathJax.startup.promise.then(() => done('ok'), e => done('error: ' + e)); }"
    )
    if not driver.execute_script("return !!document.querySelector('script[src*=mathjax]')"):
        return  # a page without math loads no MathJax
    driver.set_script_timeout(TYPESET_TIMEOUT)
    deadline = time.monotonic() + TYPESET_TIMEOUT
    state = driver.execute_async_script(script)
    while state == "none" and time.monotonic() < deadline:  # MathJax not loaded yet
        time.sleep(0.2)
        state = driver.execute_async_script(script)
    assert state in ("ok", "none"), state


@pytest.mark.parametrize("path", list(PAGES))
def test_a_built_page_renders_offline(offline_browser, tmp_path_factory, path):
    site = quick_site(tmp_path_factory)
    page = site / path
    assert page.is_file(), path
    requests = _open(offline_browser, page)
    _typeset(offline_browser)
    requests += _open_log(offline_browser)
    remote = [url for url in requests if not url.startswith(LOCAL)]
    assert remote == [], f"{path}: requests that left the file system"
    entries = offline_browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert [u for u in entries if not u.startswith(LOCAL)] == []
    text = offline_browser.execute_script("return document.body.innerText")
    assert "\\(" not in text and "\\[" not in text, f"{path}: raw TeX left"
    formulas = offline_browser.execute_script(
        "return document.querySelectorAll('mjx-container').length"
    )
    assert formulas >= PAGES[path], f"{path}: {formulas} typeset formulas"
    errors = [e for e in offline_browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == [], f"{path}: console errors"


def _open_log(driver) -> list[str]:
    """The URLs requested since the page was opened (MathJax loads parts lazily)."""
    import json

    messages = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
    return [
        m["params"]["request"]["url"]
        for m in messages
        if m["method"] == "Network.requestWillBeSent"
    ]


def test_the_check_sees_a_remote_request(offline_browser, tmp_path):
    """The harness notices a page that asks the network (and the host is refused)."""
    page = tmp_path / "remote.html"
    page.write_text(
        "<!doctype html><html><body><img src='https://example.invalid/x.png'></body></html>",
        encoding="utf-8",
    )
    requests = _open(offline_browser, page) + _open_log(offline_browser)
    assert any(url.startswith("https://example.invalid/") for url in requests)
    assert Path(page).is_file()
