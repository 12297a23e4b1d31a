"""The replay page (``mpsensor run --html``, :mod:`mpsensor.plotting.replay_html`).

The page's data are checked against the game's records here; the page itself
runs in a real headless browser: Debian's Chromium driven through its
chromedriver by Selenium (``.ci/run`` installs ``chromium chromium-driver``
with apt-get when it runs as root; elsewhere the browser tests skip and say
why).  A browser test takes about 5 s, so it runs by default.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import time
from pathlib import Path

import numpy as np
import pytest
from browser import chromium, open_page
from conftest import ROOT

from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import load_scenario
from mpsensor.plotting.replay_html import DIGITS, replay_data, replay_html, write_replay_html

SCENARIO2 = ROOT / "problems" / "scenario2.toml"
#: Sensor positions on the page vs ``events.csv`` (m): the page interpolates
#: linearly between the stored states (step ends, dt = 0.05 s) and rounds to
#: DIGITS decimals; measured on Scenario 2 <= 0.0006 m (a sensor moves at most
#: v_max dt ~ 0.05 m in a step).
POSITION_TOL = 0.01
#: A name that would run a script if it reached the page as markup.
HOSTILE = '</script><script>document.title="pwned"</script><img src=x onerror="alert(1)">&amp;'


@pytest.fixture
def result(scenario2_game):
    """Scenario 2 as its file plays it (tests/conftest.py, once per session)."""
    return scenario2_game[1]


def _renamed(result, name):
    return dataclasses.replace(result, scenario=dataclasses.replace(result.scenario, name=name))


def _page_data(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', text, re.S)
    assert m is not None
    return json.loads(m.group(1))


def test_data_are_the_records(result):
    data = replay_data(result)
    n_t, n_s = len(result.times), len(result.scenario.sensors)
    assert np.asarray(data["states"]).shape == (n_t, n_s, 3)
    np.testing.assert_allclose(data["states"], result.sensor_states, atol=10.0**-DIGITS)
    assert np.asarray(data["modes"]).shape == (n_t, n_s)
    pursuit = np.asarray(result.sensor_modes) == "pursuit"
    assert pursuit.any()
    assert np.array_equal(np.asarray(data["modes"]) == 1, pursuit)
    tp = np.asarray(result.target_positions, dtype=float)
    page_tp = data["target_positions"]
    for i in range(n_t):
        for j in range(tp.shape[1]):
            if np.isfinite(tp[i, j]).all():
                np.testing.assert_allclose(page_tp[i][j], tp[i, j], atol=10.0**-DIGITS)
            else:
                assert page_tp[i][j] == [None, None]
    assert [e["kind"] for e in data["events"]] == [e.kind.value for e in result.events]
    assert [e["sensor"] for e in data["events"]] == [
        None if e.sensor is None else e.sensor + 1 for e in result.events
    ]
    assert len(data["paths"]) == len(result.paths)
    assert [p["sensor"] for p in data["paths"]] == [p.sensor + 1 for p in result.paths]


def test_page_is_self_contained_and_escaped(result, tmp_path):
    path = write_replay_html(_renamed(result, HOSTILE), tmp_path / "replay.html")
    text = path.read_text(encoding="utf-8")
    # one data element and one script, nothing loaded from anywhere
    assert text.count("<script") == 2
    assert text.count("</script>") == 2
    assert not re.search(r"<[a-z]+[^>]*\s(src|href)\s*=", text.split("<script", 1)[0])
    assert "default-src 'none'" in text
    urls = set(re.findall(r"https?://[^\s\"'<>]+", text))
    assert urls == {"http://www.w3.org/2000/svg"}  # a namespace name, never fetched
    assert "<img" not in text
    data = _page_data(text)
    assert data["name"] == HOSTILE
    assert "innerHTML" not in text and "document.write" not in text
    assert "&lt;/script&gt;" in text.split("<body>")[0]  # the <title>, escaped


def test_write_refuses_a_planted_symlink(result, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep\n")
    (tmp_path / "replay.html").symlink_to(victim)
    with pytest.raises(InvalidArgumentError, match="must not be a symbolic link"):
        write_replay_html(result, tmp_path / "replay.html")
    assert victim.read_text() == "keep\n"


def test_run_html_writes_the_page(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(SCENARIO2), "--out", str(out), "--no-figures", "--html"]) == 0
    assert "replay.html" in capsys.readouterr().out
    data = _page_data((out / "replay.html").read_text(encoding="utf-8"))
    rows = _csv_rows(out / "events.csv")
    assert len(rows) == len(data["events"]) == 16
    for row, e in zip(rows, data["events"], strict=True):
        assert (row["kind"], row["sensor"], row["target"]) == (
            e["kind"],
            "" if e["sensor"] is None else str(e["sensor"]),
            "" if e["target"] is None else str(e["target"]),
        )
        assert float(row["time"]) == pytest.approx(e["time"], abs=10.0**-DIGITS)


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------- the browser


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    yield from chromium(tmp_path_factory.mktemp("chromium-profile"))


def _set_slider(driver, t: float) -> None:
    driver.execute_script(
        "var s = document.getElementById('time'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input'));",
        t,
    )


def _sensor_centres(driver, side: float) -> dict[int, tuple[float, float]]:
    got = driver.execute_script(
        "return Array.from(document.querySelectorAll('circle.sensor-disk')).map("
        "c => [c.dataset.sensor, c.getAttribute('cx'), c.getAttribute('cy')])"
    )
    return {int(k): (float(x), side - float(y)) for k, x, y in got}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", str(SCENARIO2), "--out", str(out), "--no-figures", "--html", "-q"]) == 0
    return out


def test_page_in_a_browser(browser, run_dir):
    page = run_dir / "replay.html"
    requests = open_page(browser, page)
    assert requests == [page.resolve().as_uri()]  # the page itself, nothing else
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
    assert browser.get_log("browser") == []  # no console message at all, errors included
    assert browser.title == "mpsensor replay: scenario2"

    rows = _csv_rows(run_dir / "events.csv")
    listed = browser.execute_script(
        "return Array.from(document.querySelectorAll('#events tr.event')).map("
        "r => Array.from(r.cells).map(c => c.textContent))"
    )
    assert [(c[0].replace(" ", "_"), c[1], c[3], c[4]) for c in listed] == [
        (r["kind"], f"{float(r['time']):.2f}", r["sensor"] or "-", r["target"] or "-") for r in rows
    ]

    side = float(load_scenario(SCENARIO2).workspace.side)
    chosen = [r for r in rows if r["kind"] in ("detect", "capture") and r["sensor_x"]]
    chosen = [chosen[0], chosen[len(chosen) // 2], chosen[-1]]  # 0.40, 6.30 and 9.40 s
    assert len({r["time"] for r in chosen}) == 3
    for r in chosen:
        _set_slider(browser, float(r["time"]))
        x, y = _sensor_centres(browser, side)[int(r["sensor"])]
        assert np.hypot(x - float(r["sensor_x"]), y - float(r["sensor_y"])) <= POSITION_TOL, r

    # a click on an event sets the slider (and the clock) to its time
    pursue = next(k for k, r in enumerate(rows) if r["kind"] == "pursue")
    browser.find_elements("css selector", "#events tr.event")[pursue].click()
    slider = float(browser.find_element("id", "time").get_attribute("value"))
    assert slider == pytest.approx(float(rows[pursue]["time"]), abs=10.0**-DIGITS)
    assert browser.find_element("id", "clock").text.startswith(f"t = {slider:.2f} s")
    pursuer = int(rows[pursue]["sensor"])
    disk = browser.find_element("css selector", f'circle.sensor-disk[data-sensor="{pursuer}"]')
    assert "pursuit" in disk.get_attribute("class").split()
    assert browser.get_log("browser") == []


def test_play_moves_the_clock(browser, run_dir):
    open_page(browser, run_dir / "replay.html")
    browser.find_element("id", "play").click()
    time.sleep(0.5)
    t = float(browser.find_element("id", "time").get_attribute("value"))
    browser.find_element("id", "play").click()  # pause
    assert 0 < t < 12.65
    assert browser.find_element("id", "play").text == "Play"


def test_hostile_name_stays_text(browser, result, tmp_path):
    page = write_replay_html(_renamed(result, HOSTILE), tmp_path / "replay.html")
    requests = open_page(browser, page)
    assert requests == [page.resolve().as_uri()]
    assert browser.get_log("browser") == []
    assert browser.title == f"mpsensor replay: {HOSTILE}"
    assert browser.find_element("tag name", "h1").text == f"Replay: {HOSTILE}"
    assert browser.execute_script("return document.querySelectorAll('img').length") == 0
    assert browser.execute_script("return document.scripts.length") == 2


def test_replay_html_is_the_written_page(result, tmp_path):
    assert write_replay_html(result, tmp_path / "r.html").read_text(encoding="utf-8") == (
        replay_html(result)
    )
