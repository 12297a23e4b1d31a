"""The style and the script of the replay page (private to
:mod:`mpsensor.plotting.replay_html`): plain JavaScript and SVG, no library.

The script reads the JSON of ``<script id="replay-data">``, builds the page
with ``document.createElement`` and sets every text with ``textContent``
(never ``innerHTML``), so names and details from a scenario stay text.
Colours follow :mod:`mpsensor.plotting.game` (blue disks in detection mode,
red in pursuit mode, the targets' colours of ``TARGET_COLOURS``).

Hooks for tests: the slider is ``input#time`` (seconds), every sensing disk
``circle.sensor-disk`` with ``data-sensor`` (from 1) and SVG coordinates
``x = cx``, ``y = side - cy`` (metres); the event list is
``table#events`` with one ``tr.event`` per event; ``button#play``.
"""

from __future__ import annotations

__all__ = ["PAGE_SCRIPT", "PAGE_STYLE"]

#: The page's CSS.
PAGE_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 12px; color: #222; }
h1 { font-size: 18px; margin: 0 0 8px; }
#controls { display: flex; gap: 10px; align-items: center; margin-bottom: 8px; }
#time { flex: 1; }
#clock { font-variant-numeric: tabular-nums; min-width: 16em; }
#main { display: flex; gap: 12px; align-items: flex-start; }
#field { width: min(70vh, 60vw); height: min(70vh, 60vw); border: 1px solid #ccc; flex: none; }
#side { flex: 1; min-width: 0; max-height: 80vh; overflow: auto; }
table { border-collapse: collapse; font-size: 12px; }
th, td { padding: 2px 6px; text-align: left; border-bottom: 1px solid #eee; }
tr.event { cursor: pointer; }
tr.event:hover { background: #eef; }
tr.event.past { color: #222; }
tr.event.future { color: #999; }
tr.event.current { background: #ffd; }
.sensor-disk.detection { fill: rgba(51,115,217,0.18); stroke: rgb(26,77,179); }
.sensor-disk.pursuit { fill: rgba(230,38,38,0.22); stroke: rgb(191,13,13); }
.legend span { display: inline-block; margin-right: 12px; white-space: nowrap; }
"""

#: The page's script (runs once the data element is in the document).
PAGE_SCRIPT = r"""
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("replay-data").textContent);
  var SVGNS = "http://www.w3.org/2000/svg";
  var COLOURS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf"];
  var PATHS = {deploy: "#ff7f0e", update: "teal", pursue: "crimson", replan: "crimson",
               agent: "#7f7f7f"};
  var side = D.side, T = D.times.length, tEnd = D.times[T - 1];
  var pad = 0.05 * side, lw = side / 400;
  var now = 0, playing = false, last = null;

  function el(tag, attrs, parent, text) {
    var e = document.createElement(tag);
    for (var k in attrs) { e.setAttribute(k, attrs[k]); }
    if (text !== undefined) { e.textContent = text; }
    if (parent) { parent.appendChild(e); }
    return e;
  }
  function sv(tag, attrs, parent) {
    var e = document.createElementNS(SVGNS, tag);
    for (var k in attrs) { e.setAttribute(k, attrs[k]); }
    if (parent) { parent.appendChild(e); }
    return e;
  }
  function Y(y) { return side - y; }
  function pts(list) {
    return list.map(function (p) { return p[0] + "," + Y(p[1]); }).join(" ");
  }
  function colour(j) { return j === null ? "#4d4d4d" : COLOURS[(j - 1) % COLOURS.length]; }
  function fmt(x) { return x === null ? "-" : x.toFixed(2); }
  function clear(g) { while (g.firstChild) { g.removeChild(g.firstChild); } }
  function tol(t) { return 1e-9 * Math.max(1, Math.abs(t)); }

  // the index of the last stored state at or before t (0 before the first)
  function indexAt(t) {
    var lo = 0, hi = T - 1, e = t + tol(t);
    if (D.times[0] > e) { return 0; }
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (D.times[mid] <= e) { lo = mid; } else { hi = mid - 1; }
    }
    return lo;
  }
  function lerp(a, b, w) { return a + (b - a) * w; }
  function angle(a, b, w) {
    var d = Math.atan2(Math.sin(b - a), Math.cos(b - a));
    return a + d * w;
  }
  // sensor states at t: linear between the stored states around t
  function posesAt(t, i) {
    var s = D.states[i];
    if (i >= T - 1 || t <= D.times[i]) { return s; }
    var w = (t - D.times[i]) / (D.times[i + 1] - D.times[i]), n = D.states[i + 1];
    return s.map(function (p, k) {
      return [lerp(p[0], n[k][0], w), lerp(p[1], n[k][1], w), angle(p[2], n[k][2], w)];
    });
  }
  function targetAt(t, i, j) {
    var p = D.target_positions[i][j];
    if (p === null || p[0] === null) { return null; }
    if (i >= T - 1 || t <= D.times[i]) { return p; }
    var n = D.target_positions[i + 1][j];
    if (n === null || n[0] === null) { return p; }
    var w = (t - D.times[i]) / (D.times[i + 1] - D.times[i]);
    return [lerp(p[0], n[0], w), lerp(p[1], n[1], w)];
  }

  // ---- the page
  el("h1", {}, document.body, "Replay: " + (D.name || "game"));
  var bar = el("div", {id: "controls"}, document.body);
  var play = el("button", {id: "play", type: "button"}, bar, "Play");
  var slider = el("input", {id: "time", type: "range", min: "0", max: String(tEnd),
                            step: "any", value: "0"}, bar);
  slider.setAttribute("aria-label", "time (s)");
  var speed = el("select", {id: "speed", "aria-label": "speed"}, bar);
  [0.25, 0.5, 1, 2, 4].forEach(function (v) {
    var o = el("option", {value: String(v)}, speed, v + "x");
    if (v === 1) { o.selected = true; }
  });
  var clock = el("span", {id: "clock"}, bar);
  var main = el("div", {id: "main"}, document.body);
  var svg = sv("svg", {id: "field", viewBox: [-pad, -pad, side + 2 * pad, side + 2 * pad].join(" "),
                       role: "img"}, main);
  sv("rect", {x: 0, y: 0, width: side, height: side, fill: "none", stroke: "black",
              "stroke-width": 3 * lw}, svg);
  D.obstacles.forEach(function (o) {
    sv("polygon", {points: pts(o), fill: "#595959", stroke: "black", "stroke-width": 2 * lw,
                   "class": "obstacle"}, svg);
  });
  var layers = {};
  ["trails", "hyp", "paths", "sensors", "targets", "detections", "captures", "labels"]
    .forEach(function (name) { layers[name] = sv("g", {id: name}, svg); });
  var aside = el("div", {id: "side"}, main);
  var legend = el("p", {"class": "legend"}, aside);
  el("span", {}, legend, "blue disk: detection mode");
  el("span", {}, legend, "red disk: pursuit mode");
  el("span", {}, legend, "dotted: planned path (+ goal)");
  el("span", {}, legend, "dashed: hypothesized track");
  el("span", {}, legend, "\u2666 detection, \u2605 capture");
  var table = el("table", {id: "events"}, aside);
  var head = el("tr", {}, el("thead", {}, table));
  ["Event", "Time (s)", "Position (m)", "Sensor", "Target", "Detail"].forEach(function (h) {
    el("th", {}, head, h);
  });
  var body = el("tbody", {}, table);
  var rows = D.events.map(function (e, k) {
    var where = e.kind === "capture" ? e.sensor_position : e.position;
    var tr = el("tr", {"class": "event", "data-index": String(k), "data-kind": e.kind,
                       "data-time": String(e.time)}, body);
    [e.kind.replace("_", " "), e.time.toFixed(2),
     where === null ? "-" : "(" + fmt(where[0]) + "," + fmt(where[1]) + ")",
     e.sensor === null ? "-" : String(e.sensor), e.target === null ? "-" : String(e.target),
     e.detail].forEach(function (c) { el("td", {}, tr, c); });
    tr.addEventListener("click", function () { stop(); setTime(e.time); });
    return tr;
  });

  // ---- drawing at time t
  function drawSensors(t, i) {
    // modes: the end of the step that holds t (events happen inside a step; as the figures)
    var poses = posesAt(t, i);
    var modes = D.modes[t > D.times[i] + tol(t) ? Math.min(i + 1, T - 1) : i];
    D.sensors.forEach(function (s, k) {
      var p = poses[k], mode = D.mode_names[modes[k]] || "detection";
      var trail = D.states.slice(0, i + 1).map(function (q) { return q[k]; });
      trail.push(p);
      sv("polyline", {points: pts(trail), fill: "none", stroke: "#595959",
                      "stroke-width": lw, "stroke-opacity": 0.8}, layers.trails);
      sv("circle", {cx: p[0], cy: Y(p[1]), r: s.radius, "class": "sensor-disk " + mode,
                    "data-sensor": String(s.number), "stroke-width": 1.5 * lw}, layers.sensors);
      if (s.platform) {
        var c = Math.cos(p[2]), sn = Math.sin(p[2]);
        var body = s.platform.map(function (v) {
          return [p[0] + c * v[0] - sn * v[1], p[1] + sn * v[0] + c * v[1]];
        });
        sv("polygon", {points: pts(body), fill: "#ff7f0e", stroke: "black",
                       "stroke-width": lw, "class": "platform"}, layers.sensors);
      }
      var label = sv("text", {x: p[0], y: Y(p[1] + 0.72 * s.radius), "font-size": side / 40,
                              "text-anchor": "middle", "dominant-baseline": "middle",
                              "font-weight": "bold", "class": "sensor-label"}, layers.labels);
      label.textContent = String(s.number);
      var tip = sv("title", {}, label);
      tip.textContent = "sensor " + s.number + (s.name ? " (" + s.name + ")" : "");
    });
  }
  function drawTargets(t, i) {
    D.targets.forEach(function (g, j) {
      var seg = [];
      function flush() {
        if (seg.length > 1) {
          sv("polyline", {points: pts(seg), fill: "none", stroke: colour(g.number),
                          "stroke-width": 2 * lw, "class": "target-track"}, layers.targets);
        }
        seg = [];
      }
      for (var k = 0; k <= i; k++) {
        var q = D.target_positions[k][j];
        if (q === null || q[0] === null) { flush(); } else { seg.push(q); }
      }
      var here = targetAt(t, i, j);
      if (here !== null) { seg.push(here); }
      flush();
      if (here !== null) {
        var m = sv("circle", {cx: here[0], cy: Y(here[1]), r: side / 120, fill: colour(g.number),
                              stroke: "black", "stroke-width": lw, "class": "target",
                              "data-target": String(g.number)}, layers.targets);
        sv("title", {}, m).textContent = "target " + g.number + (g.name ? " (" + g.name + ")" : "");
      }
    });
  }
  function star(x, y, r) {
    var out = [];
    for (var k = 0; k < 10; k++) {
      var a = Math.PI / 2 + k * Math.PI / 5, rr = k % 2 ? 0.45 * r : r;
      out.push([x + rr * Math.cos(a), y + rr * Math.sin(a)]);
    }
    return out;
  }
  function drawEvents(t) {
    var e0 = t + tol(t), size = side / 150;
    D.events.forEach(function (e, k) {
      rows[k].className = "event " + (e.time <= e0 ? "past" : "future");
      if (e.time > e0 || e.position === null) { return; }
      var x = e.position[0], y = e.position[1];
      if (e.kind === "detect") {
        sv("polygon", {points: pts([[x + size, y], [x, y + size], [x - size, y], [x, y - size]]),
                       fill: colour(e.target), stroke: "black", "stroke-width": lw / 2,
                       "class": "detection"}, layers.detections);
      } else if (e.kind === "false_alarm") {
        sv("path", {d: "M" + (x - size) + "," + Y(y - size) + "L" + (x + size) + "," + Y(y + size) +
                       "M" + (x - size) + "," + Y(y + size) + "L" + (x + size) + "," + Y(y - size),
                    stroke: "#333", "stroke-width": lw, "class": "false-alarm"},
           layers.detections);
      } else if (e.kind === "capture") {
        sv("polygon", {points: pts(star(x, y, 3 * size)), fill: "gold", stroke: "black",
                       "stroke-width": lw, "class": "capture"}, layers.captures);
        var who = e.sensor === null ? "" : " by sensor " + e.sensor;
        sv("text", {x: x + 3 * size, y: Y(y) + 5 * size, "font-size": side / 50,
                    "class": "capture-label"}, layers.labels).textContent =
          "target " + e.target + " captured" + who;
      }
    });
    var cur = D.events.filter(function (e) { return Math.abs(e.time - t) <= 1e-6; });
    rows.forEach(function (r, k) {
      if (cur.indexOf(D.events[k]) >= 0) { r.className += " current"; }
    });
  }
  function drawPlans(t) {
    var e0 = t + tol(t);
    D.tracks.forEach(function (tr) {
      var made = tr.estimates.filter(function (m) { return m[0] <= e0; });
      var latest = made.length ? made[made.length - 1][1] : null;
      if (latest !== null) {
        sv("polyline", {points: pts(latest), fill: "none", stroke: colour(tr.target),
                        "stroke-width": 1.5 * lw, "stroke-dasharray": 6 * lw + " " + 4 * lw,
                        "class": "hypothesized-track"}, layers.hyp);
      }
    });
    D.paths.forEach(function (p) {
      if (!(p.time <= e0 && e0 < p.end_time)) { return; }
      var c = PATHS[p.kind] || "#808080", g = p.waypoints[p.waypoints.length - 1];
      var s = side / 80;
      sv("polyline", {points: pts(p.waypoints), fill: "none", stroke: c, "stroke-width": 2 * lw,
                      "stroke-dasharray": lw + " " + 2 * lw, "class": "path"}, layers.paths);
      sv("path", {d: "M" + (g[0] - s) + "," + Y(g[1]) + "h" + 2 * s + "M" + g[0] + "," +
                     (Y(g[1]) - s) + "v" + 2 * s, stroke: c, "stroke-width": 2 * lw,
                  "class": "goal"}, layers.paths);
    });
  }
  function setTime(t) {
    t = Math.min(Math.max(Number(t) || 0, 0), tEnd);
    now = t;
    slider.value = String(t);
    for (var name in layers) { clear(layers[name]); }
    var i = indexAt(t);
    drawSensors(t, i);
    drawTargets(t, i);
    drawPlans(t);
    drawEvents(t);
    var e0 = t + tol(t), nd = 0, nc = 0;
    D.events.forEach(function (e) {
      if (e.time <= e0) { nd += e.kind === "detect"; nc += e.kind === "capture"; }
    });
    clock.textContent = "t = " + t.toFixed(2) + " s of " + tEnd.toFixed(2) +
      " s \u00b7 detections " + nd + " \u00b7 captures " + nc;
  }

  // ---- playing
  function stop() { playing = false; last = null; play.textContent = "Play"; }
  function frame(ms) {
    if (!playing) { return; }
    if (last !== null) {
      var t = now + (ms - last) / 1000 * Number(speed.value);
      if (t >= tEnd) { setTime(tEnd); stop(); return; }
      setTime(t);
    }
    last = ms;
    window.requestAnimationFrame(frame);
  }
  play.addEventListener("click", function () {
    if (playing) { stop(); return; }
    if (now >= tEnd) { setTime(0); }
    playing = true; play.textContent = "Pause";
    window.requestAnimationFrame(frame);
  });
  slider.addEventListener("input", function () { stop(); setTime(slider.value); });
  setTime(0);
})();
"""
