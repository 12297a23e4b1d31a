"""Invariants of the cell decomposition (sec. 3.2) on random workspaces.

References: shapely areas/predicates computed independently of the cells
(the free space is rebuilt here from the obstacles), the exact pill
(distance to the segment) for the C-target error bound.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpsensor.decomposition import c_target, configuration_space, decompose
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import Obstacle, Platform, Workspace

L = 10.0


@st.composite
def workspaces(draw):
    """Up to 4 non-overlapping convex obstacles (random triangles/quads)."""
    rng = np.random.default_rng(draw(st.integers(0, 10_000)))
    obstacles = []
    for _ in range(draw(st.integers(0, 4))):
        c = rng.uniform(1.5, 8.5, 2)
        m = int(rng.integers(3, 6))
        ang = np.sort(rng.uniform(0, 2 * np.pi, m))
        rad = rng.uniform(0.4, 1.3, m)
        verts = c + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
        poly = shapely.Polygon(verts).convex_hull
        if poly.area < 0.1:
            continue
        if any(poly.buffer(0.05).intersects(shapely.Polygon(o.array)) for o in obstacles):
            continue
        obstacles.append(Obstacle(np.asarray(poly.exterior.coords)[:-1]))
    tracks = []
    for _ in range(draw(st.integers(0, 3))):
        a = rng.uniform(0, L, 2)
        b = rng.uniform(0, L, 2)
        tracks.append(np.array([a, b]))
    platform = draw(st.sampled_from([None, Platform.square(0.3)]))
    radius = draw(st.floats(0.5, 2.0))
    return Workspace(L, obstacles), platform, radius, tracks


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(workspaces())
def test_decomposition_invariants(case):
    _check_invariants(case, "slab")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(workspaces())
def test_sweep_decomposition_invariants(case):
    """The sweep-line decomposition has the same invariants as the slab one."""
    _check_invariants(case, "sweep")


def _check_invariants(case, method):
    ws, platform, radius, tracks = case
    dec = decompose(ws, platform, radius, tracks, method=method)
    polys = dec.polygons
    side_tol = 1e-9 * L * L
    # free space rebuilt independently: C minus the obstacles grown by the platform
    cspace = configuration_space(ws, platform)
    if platform is None:
        grown = [shapely.Polygon(o.array) for o in ws.obstacles]
    else:  # obstacle ⊕ (-platform) as the hull of all vertex differences
        body = platform.placed((0, 0), 0.0)
        grown = [
            shapely.MultiPoint([v - d for v in o.array for d in body]).convex_hull
            for o in ws.obstacles
        ]
    free = cspace.difference(shapely.union_all(grown)) if grown else cspace
    assert abs(sum(p.area for p in polys) - free.area) <= 1e-9 * free.area
    # union by GEOS's snap-rounding overlay (its floating overlay can fail on the
    # near-coincident shared edges of many cells)
    union = shapely.union_all(polys, grid_size=1e-12 * L)
    assert abs(union.area - free.area) <= 1e-9 * free.area
    assert shapely.symmetric_difference(union, free, grid_size=1e-12 * L).area <= 1e-9 * free.area
    for p in polys:  # convex and valid
        assert p.is_valid
        assert p.convex_hull.area - p.area <= 1e-9 * L * L  # convex to 1e-9 L^2
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="intersects")
    for i, j in zip(a, b, strict=True):  # pairwise disjoint interiors, to rounding:
        if i < j:  # shared edges computed twice differ in the last digits, and GEOS's
            # floating overlay can fail on such near-coincident edges: use its
            # snap-rounding overlay (grid 1e-12 L)
            inter = shapely.intersection(polys[i], polys[j], grid_size=1e-12 * L)
            assert inter.area <= side_tol
    for _, d in dec.graph.nodes(data=True):  # observation cells inside their C-targets
        assert (d["kind"] == "observation") == bool(d["track"])
        for j in d["track"]:
            assert d["polygon"].difference(dec.c_targets[j]).area <= side_tol
        for j, ct in enumerate(dec.c_targets):  # and a void cell is outside every C-target
            if ct is not None and j not in d["track"]:  # snap-rounding overlay, as above:
                # a cell edge noded onto the C-target's side is near-coincident with it, and
                # the floating overlay is suspected of a whole-cell intersection seen
                # once (not reproduced)
                inter = shapely.intersection(d["polygon"], ct, grid_size=1e-12 * L)
                assert inter.area <= 1e-7 * d["polygon"].area + side_tol

    def shared_length(i, j):  # boundary of i within 1e-9 L of the boundary of j
        return polys[i].boundary.intersection(polys[j].boundary.buffer(1e-9 * L)).length

    for i, j, e in dec.graph.edges(data=True):  # arcs only for shared edges of positive length
        shared = shared_length(i, j)
        assert shared > 1e-9 * L
        # the portal: a segment on both boundaries spanning the shared part (its
        # chord; the buffered overlap may also pick up 1e-8 L of a neighbouring
        # near-parallel edge, hence 1 %)
        assert np.linalg.norm(e["portal"][1] - e["portal"][0]) == pytest.approx(
            shared, rel=1e-2, abs=1e-6
        )
        for end in e["portal"]:
            assert polys[i].boundary.distance(shapely.Point(end)) <= 1e-7 * L
            assert polys[j].boundary.distance(shapely.Point(end)) <= 1e-7 * L
    # and every such pair is an arc.  The sweep's cells meet exactly (to
    # rounding: shared walls are the same floats), so a tighter band there: a
    # 1e-9 L band also counts the steep sides of a thin triangle that touches
    # a wall at one vertex (the apex of a C-target's leftmost arc).
    band = 1e-9 * L if method == "slab" else 1e-12 * L
    for i, j in zip(a, b, strict=True):
        touch = polys[i].boundary.intersection(polys[j].boundary.buffer(band)).length
        if i < j and touch > 1e-6:
            assert dec.graph.has_edge(int(i), int(j))
    if free.geom_type == "Polygon":  # G connected when C_free is
        assert nx.is_connected(dec.graph)
    else:
        assert nx.number_connected_components(dec.graph) == len(free.geoms)


def test_locate_points():
    ws = Workspace(L, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    dec = decompose(ws, Platform.square(0.5), 1.0, [np.array([[0.0, 2.0], [10.0, 2.0]])])
    pts = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0], [0.1, 0.1], [5.0, 2.0]])
    ids = dec.locate(pts)
    assert ids[1] == -1 and ids[3] == -1  # in the C-obstacle; outside C (platform)
    for p, i in zip(pts, ids, strict=True):
        if i >= 0:
            assert dec.graph.nodes[i]["polygon"].covers(shapely.Point(p))
    assert dec.graph.nodes[ids[4]]["kind"] == "observation"


@pytest.mark.parametrize("quad_segs", [2, 8, 16])
def test_c_target_is_an_inscribed_pill_with_the_documented_error(quad_segs):
    seg = np.array([[2.0, 3.0], [7.0, 6.0]])
    r = 1.5
    pill = c_target(seg, r, quad_segs=quad_segs)
    line = shapely.LineString(seg)
    coords = np.asarray(pill.exterior.coords)
    d = np.array([line.distance(shapely.Point(c)) for c in coords])
    assert np.all(d <= r * (1 + 1e-12))  # inscribed: vertices on or inside the exact pill
    exact = line.buffer(r, quad_segs=256)
    depth = exact.hausdorff_distance(pill)
    bound = r * (1 - math.cos(math.pi / (4 * quad_segs)))
    assert depth <= bound * 1.01
    assert pill.convex_hull.area - pill.area <= 1e-12


def test_decomposition_without_obstacles_or_tracks_is_one_cell():
    dec = decompose(Workspace(L), None, 1.0)
    assert dec.graph.number_of_nodes() == 1
    assert dec.graph.nodes[0]["kind"] == "void"
    assert dec.graph.nodes[0]["polygon"].area == pytest.approx(L * L)


def test_bad_arguments():
    with pytest.raises(ValueError, match="radius: must be > 0"):
        decompose(Workspace(L), None, -1.0)
    with pytest.raises(ValueError, match="platform: must fit"):
        decompose(Workspace(1.0), Platform.square(2.0), 1.0)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(workspaces())
def test_decomposition_invariants_many_examples(case):
    """The same invariants on 300 random workspaces (``pytest -m slow``)."""
    _check_invariants(case, "slab")
    _check_invariants(case, "sweep")


# ---------------------------------------------------------------- free_start, to_dict


def test_free_start_inside_near_and_far():
    """A point in a cell is returned as is; a point outside C_free within reach
    moves to the nearest point of a cell; beyond reach there is none.

    Reference: C_free of a 0.5 m square platform is [0.25, 9.75]^2 minus the
    obstacle grown by 0.25 m, [3.75, 6.25]^2, so the nearest points are known.
    """
    ws = Workspace(L, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    dec = decompose(ws, Platform.square(0.5), 1.0)
    assert dec.free_start([2.0, 2.0], reach=0.0).tolist() == [2.0, 2.0]
    for point, nearest in (
        ([5.0, 0.0], [5.0, 0.25]),  # the platform sticks out of S
        ([5.0, 3.9], [5.0, 3.75]),  # it touches the obstacle
        ([L, L], [9.75, 9.75]),
    ):
        start = dec.free_start(point, reach=0.5)
        assert start == pytest.approx(nearest, abs=1e-6)
        assert dec.locate(start[None])[0] >= 0
    assert dec.free_start([5.0, -1.0], reach=0.5) is None
    assert dec.free_start([5.0, 5.0], reach=0.1) is None  # deep inside the C-obstacle


def test_free_start_bad_arguments_name_the_argument():
    dec = decompose(Workspace(L), None, 1.0)
    with pytest.raises(InvalidArgumentError) as info:
        dec.free_start([1.0, 1.0], reach=-1.0)
    assert info.value.argument == "reach"
    with pytest.raises(InvalidArgumentError) as info:
        dec.free_start([[1.0, 1.0], [2.0, 2.0]], reach=1.0)
    assert info.value.argument == "point"


def test_to_dict_lists_every_cell_and_arc():
    ws = Workspace(L, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    dec = decompose(ws, Platform.square(0.5), 1.0, [[[0.0, 2.0], [L, 2.0]]])
    data = dec.to_dict()
    g = dec.graph
    assert [c["id"] for c in data["cells"]] == list(g.nodes)
    assert len(data["arcs"]) == g.number_of_edges()
    for c in data["cells"]:
        poly = shapely.Polygon(c["polygon"])
        assert poly.area == pytest.approx(g.nodes[c["id"]]["area"])
        assert c["track"] == sorted(g.nodes[c["id"]]["track"])
    for a in data["arcs"]:
        assert set(a) == {"cells", "portal", "distance"} and g.has_edge(*a["cells"])
    # arcs carry portal and distance only (no undocumented attributes)
    assert all(set(e) == {"portal", "distance"} for _, _, e in g.edges(data=True))


def test_decompose_bad_arguments_are_invalid_argument_errors():
    with pytest.raises(InvalidArgumentError) as info:
        decompose("square", None, 1.0)
    assert info.value.argument == "workspace"
    with pytest.raises(InvalidArgumentError) as info:
        decompose(Workspace(1.0), Platform.square(2.0), 1.0)
    assert info.value.argument == "platform"
    with pytest.raises(InvalidArgumentError) as info:
        decompose(Workspace(L), None, 1.0, [np.zeros((3, 2))])
    assert info.value.argument == "track"


def test_the_footprint_grows_the_c_targets():
    """decompose takes a footprint in place of the radius: a disk of r gives the
    same cells; another footprint's grow makes the C-targets."""
    from dataclasses import dataclass

    from mpsensor.footprint import DiskFootprint

    ws = Workspace(L, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    track = [[[0.0, 2.0], [10.0, 2.5]]]
    by_radius = decompose(ws, Platform.square(0.5), 1.0, track)
    by_disk = decompose(ws, Platform.square(0.5), DiskFootprint(1.0), track)
    assert [p.wkb for p in by_disk.polygons] == [p.wkb for p in by_radius.polygons]
    assert c_target(track[0], DiskFootprint(1.0)).equals_exact(c_target(track[0], 1.0), 0.0)

    @dataclass(frozen=True)
    class Band(DiskFootprint):
        """A toy footprint: the segment grown into a square-ended band."""

        def grow(self, segment, *, quad_segs=8):
            return shapely.LineString(segment).buffer(self.radius, cap_style="flat")

    short = [[[2.0, 2.0], [8.0, 2.5]]]
    dec = decompose(ws, Platform.square(0.5), Band(1.0), short)
    ct = dec.c_targets[0]
    assert ct.area == pytest.approx(2.0 * math.hypot(6.0, 0.5))  # the band, inside C
    assert dec.observation_cells()
    pill = decompose(ws, Platform.square(0.5), 1.0, short).c_targets[0]
    assert ct.area < pill.area - 3.0  # no round caps (pi r^2 less, inscribed)
    with pytest.raises(InvalidArgumentError, match="radius: must be > 0"):
        decompose(ws, None, -1.0)


def test_cells_offset_by_the_last_bits_still_merge_and_connect():
    """Issue 20: whether two cells merge (and whether they get an arc) must not
    hang on a one-ulp offset of their shared wall (it decided the seed-30
    game of the default study: 29.3 s or 131.3 s)."""
    from shapely.geometry import Polygon, box

    from mpsensor.decomposition import _connect, _merge

    e = float(np.nextafter(1.0, 2.0))
    left, right = box(0, 0, 1, 1), Polygon([(e, 0), (2, 0), (2, 1), (e, 1)])
    merged = _merge(
        [(left, frozenset({0})), (right, frozenset({0}))], [0, 1], [0, 1, 2], 1e-7, 1e-8
    )
    assert len(merged) == 1 and merged[0][0].area == pytest.approx(2.0)
    g = nx.Graph()
    for i, p in enumerate((left, right)):
        g.add_node(i, centroid=np.array([p.centroid.x, p.centroid.y]))
    _connect(g, [left, right], 1e-8)
    assert list(g.edges()) == [(0, 1)]


# ---------------------------------------------------------------- sweep vs slab


def _random_field(n, side, seed):
    """Up to n non-overlapping convex obstacles (3-6 vertices) in [0, side]^2."""
    rng = np.random.default_rng(seed)
    square = shapely.box(0, 0, side, side)
    obs = []
    size = side / (3 * math.sqrt(n) + 5)
    for _ in range(50 * n):
        if len(obs) == n:
            break
        c = rng.uniform(0.03 * side, 0.97 * side, 2)
        a = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(3, 7))))
        rad = rng.uniform(0.2, 1.0, len(a)) * size
        poly = shapely.Polygon(c + np.c_[rad * np.cos(a), rad * np.sin(a)]).convex_hull
        if poly.area > 0 and square.contains(poly):
            if not any(poly.buffer(side * 0.002).intersects(o) for o in obs):
                obs.append(poly)
    return Workspace(side, [Obstacle(np.asarray(p.exterior.coords)[:-1]) for p in obs])


@pytest.mark.parametrize("seed", [0, 1])
def test_sweep_agrees_with_the_slab_decomposition(seed):
    """Free area, observation area per track, reachability and path lengths agree."""
    from mpsensor.channel import plan_pursuit_path

    side = 1000.0
    ws = _random_field(40, side, seed)
    rng = np.random.default_rng(seed + 10)
    tracks = [rng.uniform(0, side, (2, 2)) for _ in range(2)]
    decs = [decompose(ws, Platform.square(2.0), 60.0, tracks, method=m) for m in ("slab", "sweep")]
    areas = [sum(a for _, a in d.graph.nodes(data="area")) for d in decs]
    assert areas[1] == pytest.approx(areas[0], rel=1e-9)
    assert areas[0] == pytest.approx(decs[0].free_space.area, rel=1e-9)
    for j in range(len(tracks)):  # observation area of each track
        obs = [sum(d.graph.nodes[c]["area"] for c in d.observation_cells(j)) for d in decs]
        ref = decs[0].free_space.intersection(decs[0].c_targets[j]).area
        assert obs[0] == pytest.approx(ref, rel=1e-9)
        assert obs[1] == pytest.approx(ref, rel=1e-9)
    pts = rng.uniform(0, side, (300, 2, 2))
    reach = []
    for d in decs:
        comp = {c: k for k, cc in enumerate(nx.connected_components(d.graph)) for c in cc}
        a, b = d.locate(pts[:, 0]), d.locate(pts[:, 1])
        reach.append(
            [ai >= 0 and bi >= 0 and comp[ai] == comp[bi] for ai, bi in zip(a, b, strict=True)]
        )
    assert reach[0] == reach[1]
    assert sum(reach[0]) > 100  # the comparison is not vacuous
    # pursuit paths (portal midpoints, shortcut): with C-targets the cells
    # differ and so do some channels (a few % either way), the median agrees;
    # on the obstacles alone (the planning benchmark's fields) each within 1 %
    both = [i for i, r in enumerate(reach[0]) if r][:20]
    lengths = np.array([[plan_pursuit_path(d, *pts[i]).length for i in both] for d in decs])
    assert np.median(np.abs(lengths[1] / lengths[0] - 1)) <= 0.01
    bare = [decompose(ws, Platform.square(2.0), 60.0, method=m) for m in ("slab", "sweep")]
    lengths = np.array([[plan_pursuit_path(d, *pts[i]).length for i in both] for d in bare])
    np.testing.assert_allclose(lengths[1], lengths[0], rtol=0.01)


def test_trapezoids_of_a_square_with_a_square_hole():
    """Left, below, inside, above, right of the hole; arcs: 6 across walls, 2 across edges."""
    from mpsensor.decomposition.trapezoidal import trapezoids

    tz = trapezoids([shapely.box(0, 0, 10, 10), shapely.box(4, 4, 6, 6)], 1e-9)
    got = sorted(tuple(np.round(p.bounds, 12)) for p in tz.polygons)
    assert got == [
        (0, 0, 4, 10),
        (4, 0, 6, 4),
        (4, 4, 6, 6),
        (4, 6, 6, 10),
        (6, 0, 10, 10),
    ]
    assert len(tz.arcs) == 8
    lengths = sorted(np.round(np.linalg.norm(tz.portals[:, 1] - tz.portals[:, 0], axis=1), 12))
    assert lengths == [2, 2, 2, 2, 4, 4, 4, 4]


def test_decompose_method_must_be_known():
    with pytest.raises(InvalidArgumentError, match="method"):
        decompose(Workspace(L), None, 1.0, method="grid")
