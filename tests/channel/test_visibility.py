"""The exact pursuit path against a brute-force visibility graph, for both decompositions."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import shapely
from scipy.sparse.csgraph import dijkstra

from mpsensor.channel import plan_pursuit_path
from mpsensor.channel.visibility import SLACKS, shortest_path
from mpsensor.decomposition import decompose
from mpsensor.scenario import Obstacle, Platform, Workspace


def _field(seed: int, count: int = 7, side: float = 100.0) -> Workspace:
    """Random convex obstacles 3 m apart (seeded)."""
    rng = np.random.default_rng(seed)
    polys: list[shapely.Polygon] = []
    while len(polys) < count:
        c = rng.uniform(15.0, side - 15.0, 2)
        a = np.sort(rng.uniform(0.0, 2 * np.pi, int(rng.integers(3, 7))))
        r = rng.uniform(4.0, 12.0, len(a))
        poly = shapely.Polygon(c + np.c_[r * np.cos(a), r * np.sin(a)]).convex_hull
        if poly.area > 1.0 and not any(poly.buffer(3.0).intersects(o) for o in polys):
            polys.append(poly)
    return Workspace(side, [Obstacle(np.asarray(p.exterior.coords)[:-1]) for p in polys])


def _brute_force(dec, a, b) -> float:
    """Dijkstra on the full visibility graph: every ring vertex of C_free, every
    pair tested with shapely's covers (an independent, quadratic computation)."""
    free = dec.free_space.buffer(1e-9 * dec.configuration_space.length)
    rings = [dec.free_space.exterior, *dec.free_space.interiors]
    pts = np.vstack([np.asarray(r.coords)[:-1] for r in rings] + [a[None], b[None]])
    i, j = np.triu_indices(len(pts), 1)
    seen = shapely.covers(free, shapely.linestrings(np.stack([pts[i], pts[j]], axis=1)))
    w = np.linalg.norm(pts[i] - pts[j], axis=1)
    graph = sp.csr_matrix((w[seen], (i[seen], j[seen])), shape=(len(pts), len(pts)))
    return float(dijkstra(graph, directed=False, indices=len(pts) - 2)[len(pts) - 1])


@pytest.mark.parametrize("seed", [1300, 1301])
def test_exact_length_is_the_brute_force_shortest_for_both_decompositions(seed):
    ws = _field(seed)
    rng = np.random.default_rng(seed)
    decs = [decompose(ws, Platform.square(1.0), 5.0, method=m) for m in ("slab", "sweep")]
    checked = 0
    for a, b in rng.uniform(2.0, 98.0, (40, 2, 2)):
        if np.any(decs[0].locate(np.array([a, b])) < 0):
            continue
        ref = _brute_force(decs[0], a, b)
        for dec in decs:
            r = plan_pursuit_path(dec, a, b, exact=True)
            assert r.length == pytest.approx(ref, rel=1e-9)
            pad = 1e-9 * dec.configuration_space.length
            assert dec.free_space.buffer(pad).covers(shapely.LineString(r.waypoints))
        checked += 1
    assert checked >= 20


def test_a_detour_longer_than_the_thin_ellipses_is_found_under_the_channel_bound():
    # just left and right of the 2 x 8 wall: over the top, 4.5x the straight line
    ws = Workspace(10.0, [Obstacle([[4.0, 1.0], [6.0, 1.0], [6.0, 9.0], [4.0, 9.0]])])
    a, b = np.array([3.9, 5.0]), np.array([6.1, 5.0])
    expected = 2 * np.hypot(0.1, 4.0) + 2.0
    assert expected > SLACKS[-1] * 2.2
    for method in ("slab", "sweep"):
        dec = decompose(ws, None, 1.0, method=method)
        assert shortest_path(dec, a, b) is None  # not within the thin ellipses
        r = plan_pursuit_path(dec, a, b, exact=True)
        assert r.length == pytest.approx(expected, rel=1e-8)
        assert shortest_path(dec, a, b, 0.99 * expected) is None
