"""The browser tests' request log (``tests/browser.py``): what it counts as the page's.

The start page of a fresh headless Chromium (``chrome://new-tab-page-third-party/``)
may still be loading when :func:`browser.open_page` drains the log; its requests
(``chrome://`` resources and a ``data:`` GIF, both seen in CI under load) are not the
page's. What a page under test requests itself, ``data:`` URLs included, is.
"""

from __future__ import annotations

import pytest
from browser import _browser_own, chromium, open_page

GIF = "data:image/gif;base64,R0lGODlhAQABAAAAACH5BAEKAAEALAAAAAABAAEAAAICTAEAOw=="
START = "chrome://new-tab-page-third-party/"


def _params(url: str, document: str) -> dict:
    """A ``Network.requestWillBeSent`` event's parameters, as the performance log has them."""
    return {"request": {"url": url}, "documentURL": document, "type": "Image"}


@pytest.mark.parametrize(
    ("url", "document", "own"),
    [
        (GIF, START, True),  # the start page's image (the CI failure of stop 34)
        ("chrome://resources/images/icon_clear_old.svg", START, True),
        (GIF, "file:///tmp/page.html", False),  # the page's own data: image
        ("file:///tmp/page.html", "file:///tmp/page.html", False),  # the page itself
        ("https://example.invalid/x.png", "file:///tmp/page.html", False),
    ],
)
def test_the_browsers_own_requests(url, document, own):
    assert _browser_own(_params(url, document)) is own


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    yield from chromium(tmp_path_factory.mktemp("chromium-profile"))


def test_a_pages_own_requests_are_listed(browser, tmp_path):
    page = tmp_path / "page.html"
    page.write_text(f'<html><body><img src="{GIF}"><img src="x.png"></body></html>')
    requests = open_page(browser, page)
    assert sorted(requests) == sorted([page.resolve().as_uri(), (tmp_path / "x.png").as_uri(), GIF])
