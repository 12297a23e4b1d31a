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

import time
from pathlib import Path

import pytest
from browser import chromium, open_page, requested
from test_docs import quick_site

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
    profile = tmp_path_factory.mktemp("chromium-profile")
    # the network blocked
    yield from chromium(profile, ("--host-resolver-rules=MAP * ~NOTFOUND",), page_load_timeout=60)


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
    requests = open_page(offline_browser, page)
    _typeset(offline_browser)
    requests += requested(offline_browser)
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


def test_the_check_sees_a_remote_request(offline_browser, tmp_path):
    """The harness notices a page that asks the network (and the host is refused)."""
    page = tmp_path / "remote.html"
    page.write_text(
        "<!doctype html><html><body><img src='https://example.invalid/x.png'></body></html>",
        encoding="utf-8",
    )
    requests = open_page(offline_browser, page) + requested(offline_browser)
    assert any(url.startswith("https://example.invalid/") for url in requests)
    assert Path(page).is_file()
