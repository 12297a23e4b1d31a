"""benchmarks/tracking.py (issue 21): the detection streams, the adapters from the
trackers' outputs to the metrics' inputs, and a quick run through the associator."""

from __future__ import annotations

import json
import math
import sys
from datetime import timedelta
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))
import _streams as S  # noqa: E402
import _trackers as T  # noqa: E402
import tracking  # noqa: E402

FLD = S.FIELD


def _centre(i, t):
    return FLD.sensor_position(i, t)


def test_field_patrol_is_continuous_and_piecewise_linear():
    t = np.linspace(0.0, 20.0, 4001)
    for i in (0, 4, 8):
        p = _centre(i, t)
        step = np.hypot(*np.diff(p, axis=0).T)
        # speed 1 m/s everywhere (a kink at the turns only shortens a chord)
        assert np.all(step <= FLD.patrol_speed * (t[1] - t[0]) + 1e-12)
        assert np.max(np.hypot(*(p - FLD.centres()[i]).T)) == pytest.approx(FLD.patrol_half)
    turns = FLD.sensor_turns(0.0, 10.0)
    assert np.allclose(np.diff(turns), FLD.half_period)
    # between two turns the velocity is the one the field reports
    a, b = turns[0] + 0.1, turns[0] + 0.5
    v = (_centre(3, b) - _centre(3, a)) / (b - a)
    assert np.allclose(v, FLD.sensor_velocity(3, a))


def test_piecewise_straight_motion():
    m = S.PiecewiseStraight(
        (0.0, 5.0), 0.0, 0.5, 2.0, changes=(6.0, 10.0), turns=(math.pi / 2, -1.0)
    )
    assert m.position(6.0).tolist() == pytest.approx([2.0, 5.0])
    assert m.position(8.0).tolist() == pytest.approx([2.0, 6.0])  # turned left
    assert np.allclose(m.velocity(6.0), [0.0, 0.5])  # the leg after a change at t
    assert m.course_changes(0.0, 6.0).tolist() == [6.0]
    assert m.course_changes(6.0, 20.0).tolist() == [10.0]  # half-open: (6, 20]
    ts = np.linspace(2.0, 14.0, 1201)
    speeds = np.hypot(*np.diff(m.position(ts), axis=0).T) / (ts[1] - ts[0])
    assert np.all(speeds <= 0.5 + 1e-9) and np.median(speeds) == pytest.approx(0.5)
    exit_ = m.exit_time(10.0)
    assert np.min(m.position(exit_)) == pytest.approx(0.0, abs=1e-9) or np.max(
        m.position(exit_)
    ) == pytest.approx(10.0)


def test_manoeuvring_targets_change_course_inside_s():
    for seed in range(40):
        st = S.make_stream(S.StreamSpec(motion="manoeuvre"), seed)
        for j, m in enumerate(st.motions):
            inside = m.course_changes(st.t_in[j], st.t_out[j], FLD.side)
            assert inside.size >= 1, (seed, j)
            # speed constant, heading changes
            assert np.hypot(*m.velocity(float(inside[0]))) == pytest.approx(m.speed)


def test_streams_are_deterministic_and_paired():
    spec = S.StreamSpec(model="entry", fa_rate=0.1, noise=0.02, motion="manoeuvre")
    a, b = S.make_stream(spec, 7), S.make_stream(spec, 7)
    assert a.detections == b.detections
    assert a.detections != S.make_stream(spec, 8).detections
    # the targets of a seed are shared by every setting of the same motion
    other = S.make_stream(S.StreamSpec(model="scan", motion="manoeuvre"), 7)
    assert np.allclose(a.t_in, other.t_in) and np.allclose(a.t_out, other.t_out)
    assert [d.time for d in a.detections] == sorted(d.time for d in a.detections)


@pytest.mark.parametrize("model", ["entry", "scan"])
def test_false_alarms_are_poisson(model):
    spec = S.StreamSpec(model=model, fa_rate=0.1)
    counts = []
    for seed in range(150):
        st = S.make_stream(spec, seed)
        fa = [d for d in st.detections if d.target is None]
        counts.append(len(fa))
        for d in fa:  # uniform in the disk (clipped to S: still in the disk, centres in S)
            c = _centre(d.sensor, d.time)
            assert math.hypot(*(np.array(d.position) - c)) <= FLD.radius + 1e-9
            assert (d.entry is not None) == (model == "entry")
    n_s = len(FLD.centres())
    if model == "entry":
        mean = 0.1 * n_s * FLD.t_max
    else:
        mean = 0.1 * spec.scan_interval * n_s * (math.floor(FLD.t_max / spec.scan_interval) + 1)
    c = np.asarray(counts, dtype=float)
    # mean within 4 standard errors of the Poisson mean; dispersion index near 1
    assert abs(c.mean() - mean) <= 4.0 * math.sqrt(mean / c.size)
    assert 0.7 <= c.var(ddof=1) / mean <= 1.4


def _crossings(st, j, i, dt=2e-3):
    """Outside -> inside crossings of target j into disk i on a fine grid (independent)."""
    t = np.arange(st.t_in[j], st.t_out[j], dt)
    p = st.motions[j].position(t, FLD.side)
    inside = np.hypot(*(p - _centre(i, t)).T) <= FLD.radius
    k = np.flatnonzero(~inside[:-1] & inside[1:])
    return t[k + 1]


def test_entry_detections_exactly_at_disk_entries():
    spec = S.StreamSpec(model="entry", motion="manoeuvre")
    n_checked = 0
    for seed in range(8):
        st = S.make_stream(spec, seed)
        for j in range(FLD.n_targets):
            for i in range(len(FLD.centres())):
                got = sorted(
                    d.time
                    for d in st.detections
                    if d.target == j and d.sensor == i and d.entry is not None
                )
                want = _crossings(st, j, i)
                assert len(got) == len(want), (seed, j, i, got, want)
                assert np.allclose(got, want, atol=3e-3)
                n_checked += len(got)
        for d in st.detections:
            if d.target is None or d.entry is None:
                continue
            # on the circle, the disk's centre and velocity as reported, noise 0
            c = _centre(d.sensor, d.time)
            assert np.allclose(d.entry.centre, c)
            assert math.hypot(*(np.array(d.position) - c)) == pytest.approx(FLD.radius, abs=1e-9)
            assert np.allclose(d.position, st.motions[d.target].position(d.time, FLD.side))
    assert n_checked > 50


def test_scan_detections_only_inside_disks_and_every_one():
    spec = S.StreamSpec(model="scan", motion="cross")
    for seed in range(5):
        st = S.make_stream(spec, seed)
        got = set()
        for d in st.detections:
            assert d.time / spec.scan_interval == pytest.approx(round(d.time / spec.scan_interval))
            if d.target is None:
                continue
            assert math.hypot(*(np.array(d.position) - _centre(d.sensor, d.time))) <= FLD.radius
            got.add((round(d.time, 6), d.sensor, d.target))
        want = set()
        for ts in np.arange(0.0, FLD.t_max + 1e-9, spec.scan_interval):
            q = st.truth_at(ts)
            for j in range(FLD.n_targets):
                if np.isnan(q[j, 0]):
                    continue
                for i in range(len(FLD.centres())):
                    if math.hypot(*(q[j] - _centre(i, ts))) <= FLD.radius:
                        want.add((round(ts, 6), i, j))
        assert got == want


def test_frames_extrapolate_and_drop_estimates_outside_s():
    st = S.make_stream(S.StreamSpec(), 0)
    h = T._Hist(5, [(10.0, np.array([1.0, 1.0]), np.array([-0.2, 0.0])), (30.0, None, None)])
    frames = {f.time: f for f in T._frames(st, [h])}
    assert frames[9.5].track_ids == ()  # before its first estimate
    assert frames[12.0].track_ids == (5,)
    assert frames[12.0].estimates[0].tolist() == pytest.approx([0.6, 1.0])
    assert frames[16.0].track_ids == ()  # extrapolated outside S: not reported
    assert frames[30.0].track_ids == ()  # deleted


def _fake_state(t, x, meas=None, multi=False):
    if meas is None:
        hyp = None
    elif multi:  # JPDA: the heaviest detection hypothesis, heavier than the miss
        hyp = [_Miss(0.2), _Hit(0.7, meas), _Hit(0.1, object())]
    else:
        hyp = _Hit(1.0, meas)
    return SimpleNamespace(
        timestamp=T.START + timedelta(seconds=t),
        state_vector=np.array([[x[0]], [x[1]], [x[2]], [x[3]]]),
        hypothesis=hyp,
    )


class _Hit:
    def __init__(self, w, m):
        self.weight, self.measurement = w, m

    def __bool__(self):
        return True


class _Miss(_Hit):
    def __init__(self, w):
        super().__init__(w, None)

    def __bool__(self):
        return False


@pytest.mark.parametrize("multi", [False, True])
def test_stonesoup_adapter_without_stonesoup(multi):
    """Stone Soup tracks (duck-typed) -> the metrics' tracks and estimates."""
    st = S.make_stream(S.StreamSpec(model="scan"), 1)
    j = max(range(FLD.n_targets), key=lambda j: sum(d.target == j for d in st.detections))
    mine = [d for d in st.detections if d.target == j][:3]
    assert len(mine) == 3
    meas = [object() for _ in mine]
    truth_of = {id(m): d for m, d in zip(meas, mine, strict=True)}
    states = [
        _fake_state(d.time, (d.position[0], 0.1, d.position[1], 0.0), m, multi)
        for d, m in zip(mine, meas, strict=True)
    ]
    states.append(_fake_state(mine[-1].time + 1.0, (5.0, 0.1, 5.0, 0.0)))  # a prediction
    trk = SimpleNamespace(states=states)
    released = {1: mine[1].time}
    hists, tracks = T.stonesoup_result({1: trk}, released, {1: 50.0}, truth_of, k=3)
    assert tracks[0].detections == tuple(mine)  # the stream's records, with their truth
    assert tracks[0].n_times == len({d.time for d in mine})
    # estimates only from the release on, then the deletion
    assert hists[0].entries[0][0] == pytest.approx(mine[1].time)
    assert hists[0].entries[-1] == (50.0, None, None)


@pytest.mark.stonesoup
def test_stonesoup_trackers_map_their_tracks():
    pytest.importorskip("stonesoup")
    st = S.make_stream(S.StreamSpec(model="scan", motion="cross"), 2)
    for kind in ("gnn", "jpda"):
        res = T.run(st, kind, {kind: T.SSParams(min_points=2)})
        assert res.metrics.purity == pytest.approx(1.0)  # no false alarms
        assert res.metrics.completeness > 0.5
        assert res.n_batches == len(st.batches())


def test_verdicts():
    def r(motion, assoc, ss):
        mk = lambda v: {k: {"mean": v[k]} for k in v}  # noqa: E731
        return {"spec": {"motion": motion}, "trackers": {"assoc": mk(assoc), "gnn": mk(ss)}}

    base = dict(
        ospa=0.2,
        gospa=0.2,
        purity=1.0,
        completeness=0.9,
        switches_per_target=0.0,
        fragmentations=0.0,
    )
    worse = dict(base, purity=0.9)
    v = tracking.verdicts({"a": r("cross", base, worse), "b": r("cross", worse, base)})
    assert all(x["met"] for x in v if x["setting"] == "a")
    assert [x["metric"] for x in v if x["setting"] == "b" and not x["met"]] == ["purity"]
    v = tracking.verdicts({"m": r("manoeuvre", worse, base)})
    assert [x["metric"] for x in v] == ["switches_per_target", "gospa"]
    # an extra tracker (here assoc_conf_prov) is judged when it was run
    m = r("manoeuvre", base, dict(base, gospa=0.1))
    m["trackers"]["assoc_conf_prov"] = {k: {"mean": v} for k, v in base.items()}
    m["trackers"]["assoc_conf_prov"]["gospa"] = {"mean": 0.05}
    v = tracking.verdicts({"m": m})
    assert [(x["tracker"], x["metric"], x["met"]) for x in v] == [
        ("assoc", "switches_per_target", True),
        ("assoc", "gospa", False),
        ("assoc_conf_prov", "switches_per_target", True),
        ("assoc_conf_prov", "gospa", True),
    ]


def test_quick_run_through_the_associator(tmp_path):
    out = tmp_path / "t.json"
    doc = tracking.main(
        [
            "--quick",
            "--trackers",
            "assoc,assoc_noneg",
            "--settings",
            "entry/fa0.02/sd0.02/cross",
            "--out",
            str(out),
        ]
    )
    saved = json.loads(out.read_text())
    assert saved["streams_per_setting"] == 2
    prov = saved["provenance"]  # benchmarks/_bench.provenance()/finish()
    assert prov["commit"] == "unknown" or len(prov["commit"]) == 40
    assert prov["wall_s"] >= 0 and "load_at_end" in prov and "commit" not in saved
    (res,) = saved["results"].values()
    for tr in ("assoc", "assoc_noneg"):
        m = res["trackers"][tr]
        assert m["gospa"]["n"] == 2
        assert 0.0 <= m["ospa"]["mean"] <= 1.0 and 0.0 <= m["purity"]["mean"] <= 1.0
        assert m["ms_per_update"]["mean"] > 0
    assert doc["results"].keys() == saved["results"].keys()


def test_settings_filter_takes_every_part_and_the_bridge_rows(tmp_path):
    """--settings "scan/fa0/sd0/,manoeuvre": the one setting with both parts;
    the bridge rows are the same streams with bridge_single on."""
    out = tmp_path / "t.json"
    argv = ["--quick", "--trackers", "assoc_conf,assoc_conf_bridge", "--out", str(out)]
    doc = tracking.main([*argv, "--settings", "scan/fa0/sd0/,manoeuvre"])
    assert list(doc["results"]) == ["scan/fa0/sd0/manoeuvre"]
    trs = doc["results"]["scan/fa0/sd0/manoeuvre"]["trackers"]
    assert set(trs) == {"assoc_conf", "assoc_conf_bridge"}
    assert trs["assoc_conf_bridge"]["gospa"]["n"] == 2


def test_graft_reads_old_top_level_and_new_provenance_stamps(tmp_path):
    """A base stamped the old way (top-level ``commit``) and a run stamped by
    ``_bench`` (``provenance``): the base's replaced row is renamed by its commit,
    the graft records the new run's commit."""
    row = {"gospa": {"mean": 0.5, "ci95": 0.0, "n": 1}}
    spec = {"motion": "manoeuvre"}
    base = {
        "commit": "a" * 40,
        "seeds": [0, 1],
        "results": {"s": {"spec": spec, "trackers": {"assoc": row}}},
    }
    new = {
        "seeds": [0, 1],
        "wall_s": 1.0,
        "provenance": {"commit": "b" * 40, "dirty": False, "command": "x", "wall_s": 2.0},
        "results": {"s": {"spec": spec, "trackers": {"assoc": row}}},
    }
    paths = [tmp_path / "base.json", tmp_path / "new.json"]
    for path, doc in zip(paths, (base, new), strict=True):
        path.write_text(json.dumps(doc))
    out = tracking.graft(str(paths[0]), str(paths[1]), str(tmp_path / "out.json"))
    assert set(out["results"]["s"]["trackers"]) == {"assoc", "assoc_aaaaaaa"}
    (g,) = out["grafted"]
    assert g["commit"] == "b" * 40 and g["seeds"] == [0, 1] and g["wall_s"] == 2.0


def test_the_package_never_imports_stonesoup():
    from conftest import ROOT

    hits = [p for p in (ROOT / "mpsensor").rglob("*.py") if "stonesoup" in p.read_text()]
    assert hits == []
