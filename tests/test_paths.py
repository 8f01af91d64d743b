"""The path kinds: derivatives against finite differences, length against a
fine polyline, normalised arc length, the corner blends' continuity, the
spline's interpolation and smoothness, the contour fit, projection (the
figure eight's crossing included), the in-plane turn beta, and every bad
input of a task's path section."""

import math

import numpy as np
import pytest
import yaml

from irb_drake.formats.task_file import PATH_READERS, TASKS_DIR, load_task, read_path
from irb_drake.planning.problem import splines
from irb_drake.planning.problem.paths import NEAR_WINDOW, Contour, RoundedPolygon, place
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import TaskError

PLACEMENTS = [Placement(alpha=0.4, x_c=0.8, z_c=0.3),
              Placement(alpha=1.1, beta=0.7, gamma=0.3, x_c=0.7, y_c=-0.1, z_c=0.1)]


def _ellipse(n: int, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """n points [mm] of a tilted, wavy closed edge (150 x 90 mm, 5 mm out of plane)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    points = np.stack([150 * np.cos(t), 90 * np.sin(t) + 10 * np.sin(3 * t),
                       5 * np.sin(2 * t)], axis=1)
    return points + np.random.default_rng(seed).normal(0.0, noise, points.shape)


def _write_csv(folder, points, close=True) -> str:
    rows = np.vstack([points, points[:1]]) if close else points
    path = folder / "edge.csv"
    path.write_text("x_mm,y_mm,z_mm\n" + "\n".join(",".join(f"{v:.6f}" for v in r)
                                                   for r in rows) + "\n")
    return str(path)


@pytest.fixture(scope="module")
def contour(tmp_path_factory):
    folder = tmp_path_factory.mktemp("contour")
    return read_path("contour_csv", {"file": _write_csv(folder, _ellipse(240, noise=0.05)),
                                     "tolerance_mm": 0.2}, folder)[0]


@pytest.fixture(scope="module")
def paths(contour):
    """One path of every kind: the shipped shapes and a measured contour."""
    shipped = {name: load_task(name).path for name in
               ("circle_r15", "rectangle_glue", "contour_spline", "figure_eight")}
    out = dict(shipped, contour_csv=contour)
    assert {p.kind for p in out.values()} == set(PATH_READERS)
    return out


NAMES = ["circle_r15", "rectangle_glue", "contour_spline", "figure_eight", "contour_csv"]


def _away_from_joints(path, count: int, seed: int = 1) -> np.ndarray:
    """theta of ``count`` random points at least 1e-3 rad from any piece joint
    (where a polygon's third derivative may jump)."""
    theta = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, 4 * count)
    if hasattr(path, "curve"):
        joints = path.curve.piece_starts / path.length() * 2 * np.pi
        gap = np.min(np.abs(theta[:, None] - joints[None, :]), axis=1)
        theta = theta[gap > 1e-3]
    return theta[:count]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_derivatives_equal_finite_differences(paths, name, placement):
    path = paths[name]
    theta = _away_from_joints(path, 40)
    h = 1e-5
    centre, ahead, behind = (path.tcp(theta + d, placement) for d in (0.0, h, -h))
    for lower, higher in (("p", "dp"), ("dp", "ddp"), ("ddp", "dddp"), ("dddp", "ddddp")):
        fd = (getattr(ahead, lower) - getattr(behind, lower)) / (2 * h)
        scale = max(1.0, np.abs(getattr(centre, higher)).max())
        assert getattr(centre, higher) == pytest.approx(fd, abs=1e-7 * scale)


@pytest.mark.parametrize("name", NAMES)
def test_length_equals_fine_polyline_and_theta_is_arc_length(paths, name):
    path = paths[name]
    theta = np.linspace(0.0, 2 * np.pi, 40001)
    jet = path.tcp(theta, Placement())
    polyline = np.linalg.norm(np.diff(jet.p, axis=0), axis=1).sum()
    assert path.length() == pytest.approx(polyline, rel=1e-7)
    # Normalised arc length: |dP/dtheta| = L / (2 pi) everywhere.
    speed = np.linalg.norm(jet.dp, axis=1)
    assert speed == pytest.approx(np.full_like(speed, path.length() / (2 * np.pi)), rel=1e-10)
    # The loop closes: theta = 2 pi is theta = 0.
    assert jet.p[-1] == pytest.approx(jet.p[0], abs=1e-12)


def test_rectangle_is_its_edges_and_blends():
    """400 x 300 mm, r = 40 mm: straight parts on the edges, tangent points
    40 mm from each vertex, each blend the quintic Bezier of its control
    points (de Casteljau, independent of the power-basis conversion)."""
    path = load_task("rectangle_glue").path
    corners = [piece for piece in range(path.curve.pieces) if path._corner[piece]]
    assert len(corners) == 4 and path.curve.pieces == 8
    straight = 2 * (320 + 220) * 1e-3
    blends = path.length() - straight
    s = np.linspace(0, 1, 20001)
    # The corner at (200, -150): from (160, -150) to (200, -110); a = 0.35 sqrt(cos 45 deg) d.
    a = 0.35 * math.sqrt(math.cos(math.pi / 4)) * 0.04
    control = np.array([[0.16, -0.15], [0.16 + a, -0.15], [0.16 + 2 * a, -0.15],
                        [0.2, -0.11 - 2 * a], [0.2, -0.11 - a], [0.2, -0.11]])

    def casteljau(u):
        points = control.copy()
        while len(points) > 1:
            points = (1 - u) * points[:-1] + u * points[1:]
        return points[0]

    bezier = np.array([casteljau(u) for u in s])
    assert blends / 4 == pytest.approx(np.linalg.norm(np.diff(bezier, axis=0), axis=1).sum(),
                                       rel=1e-6)
    start = path.curve.piece_starts[1] / path.length() * 2 * np.pi
    end = path.curve.piece_starts[2] / path.length() * 2 * np.pi
    on_path = path.local(np.linspace(start, end, 201)).p[:, :2]
    gaps = np.min(np.linalg.norm(on_path[:, None, :] - bezier[None, :, :], axis=2), axis=1)
    assert gaps.max() < 3e-6          # the sampling of the Bezier curve: 3 um apart
    # Straight edges: the first piece runs along y = -150 mm from x = -160 to 160 mm.
    edge = path.local(np.linspace(0, start, 50)).p
    assert edge[:, 1] == pytest.approx(np.full(50, -0.15), abs=1e-14)
    assert edge[0, 0] == pytest.approx(-0.16) and edge[-1, 0] == pytest.approx(0.16)


@pytest.mark.parametrize("vertices, radius", [
    ([[-200, -150], [200, -150], [200, 150], [-200, 150]], 40.0),
    ([[0, 0], [300, 0], [120, 80], [60, 250]], 15.0),   # sharp and obtuse corners
    # A D: gentle corners, whose blends take 11 mm of 67 mm edges at r = 35 mm.
    ([[-175, -125], [87.5, -108.3], [151.6, -62.5], [175, 0], [151.6, 62.5], [87.5, 108.3],
      [-175, 125]], 35.0),
])
def test_corner_blends_are_curvature_continuous(vertices, radius):
    path, _ = read_path("rounded_polygon", {"vertices_mm": vertices,
                                            "corner_radius_mm": radius}, None)
    joints = path.curve.piece_starts[:-1] / path.length() * 2 * np.pi
    eps = 1e-7
    before, after = path.local(joints - eps), path.local(joints + eps)
    k = path.length() / (2 * np.pi)
    dense = path.local(np.linspace(0, 2 * np.pi, 20001))
    # Across each joint a derivative changes by at most 2 eps times the next one's
    # largest value: no jump (a line meeting a circular fillet would jump by k^2 / r).
    for lower, higher in (("p", "dp"), ("dp", "ddp"), ("ddp", "dddp")):
        jump = np.abs(getattr(after, lower) - getattr(before, lower)).max()
        assert jump <= 2.5 * eps * np.abs(getattr(dense, higher)).max(), lower
    assert k ** 2 / (radius * 1e-3) > 1e4 * 2.5 * eps * np.abs(dense.dddp).max()
    # The blends do bend: the curvature inside a corner is about 1 / r.
    kappa = np.linalg.norm(dense.ddp, axis=1) / k ** 2
    assert 1.0 / (radius * 1e-3) < kappa.max() < 1.3 / (radius * 1e-3)   # 156 deg: 1.24 / r


def test_spline_interpolates_its_waypoints_and_is_c4():
    task = load_task("contour_spline")
    path = task.path
    waypoints = path.waypoints
    for w in waypoints:
        assert path.local(np.array([path.project_local(w)])).p[0] == pytest.approx(w, abs=1e-12)
    # theta = 0 at the first waypoint.
    assert path.local(np.array([0.0])).p[0] == pytest.approx(waypoints[0], abs=1e-12)
    # C3 in arc length at the knots (the pieces' joints): third derivative continuous.
    joints = path.curve.piece_starts[:-1] / path.length() * 2 * np.pi
    eps = 1e-6
    before, after = path.local(joints - eps), path.local(joints + eps)
    scale = np.abs(path.local(np.linspace(0, 2 * np.pi, 2001)).dddp).max()
    assert np.abs(after.dddp - before.dddp).max() < 1e-4 * scale


def test_periodic_quintic_reproduces_a_periodic_polynomial_loop():
    """A closed curve of trigonometric polynomials sampled at uneven knots:
    the spline interpolates the knots exactly and converges to the curve."""
    errors = []
    for n in (24, 48):
        t = (np.arange(n) + 0.4 * np.random.default_rng(2).uniform(-1, 1, n)) * 2 * np.pi / n
        p = np.stack([np.cos(t), np.sin(2 * t) / 2, np.zeros(n)], axis=1)
        knots = splines.PeriodicQuintic.on_knots(splines.chord_lengths(p))
        curve = splines.PolyCurve(knots.coefficients(p))
        # Knot values are interpolated exactly.
        assert curve.jet(np.arange(n), np.zeros(n)).p == pytest.approx(p, abs=1e-14)
        exact_t = np.linspace(0, 2 * np.pi, 40001)
        exact = np.stack([np.cos(exact_t), np.sin(2 * exact_t) / 2, 0 * exact_t], axis=1)
        points = curve.arc_jet(np.linspace(0, curve.length, 1001)).p
        errors.append(max(np.min(np.linalg.norm(exact - q, axis=1)) for q in points))
    assert errors[1] < errors[0] / 8      # converges (about h^4 or faster)
    assert errors[1] < 5e-4


def test_contour_fit_is_within_tolerance_and_near_the_true_edge(contour, tmp_path):
    assert 0.0 < contour.fit_deviation <= 0.2e-3
    _, record = read_path("contour_csv", {"file": _write_csv(tmp_path, _ellipse(240, noise=0.05)),
                                          "tolerance_mm": 0.2}, tmp_path)
    assert record["fit_deviation_mm"] == pytest.approx(contour.fit_deviation * 1e3)
    assert record["points"] == 240
    true = _ellipse(20000) * 1e-3
    fitted = contour.local(np.linspace(0, 2 * np.pi, 500, endpoint=False)).p
    distance = max(np.min(np.linalg.norm(true - p, axis=1)) for p in fitted)
    assert distance < 0.2e-3            # smoothing removed the 0.05 mm noise, no more
    true_length = np.linalg.norm(np.diff(np.vstack([true, true[:1]]), axis=0), axis=1).sum()
    assert contour.length() == pytest.approx(true_length, rel=1e-3)


def test_a_tighter_tolerance_follows_the_points_more_closely(tmp_path):
    points = _ellipse(120, noise=0.1, seed=4)
    file = _write_csv(tmp_path, points)
    loose, _ = read_path("contour_csv", {"file": file, "tolerance_mm": 0.5}, tmp_path)
    tight, _ = read_path("contour_csv", {"file": file, "tolerance_mm": 0.05}, tmp_path)
    assert tight.fit_deviation <= 0.05e-3 < loose.fit_deviation <= 0.5e-3


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_projection_recovers_theta_on_and_near_the_path(paths, name, placement):
    path = paths[name]
    theta = (np.arange(24) + 0.37) * 2 * np.pi / 24
    tcp = path.tcp(theta, placement)
    normal = placement.rotation()[:, 2]
    for p, t, dp, ddp in zip(tcp.p, theta, tcp.dp, tcp.ddp):
        assert _angle(path.projector(placement)(p), t) < 1e-9
        assert _angle(path.projector(placement)(p, near=t + 0.05), t) < 1e-9
        # 2 mm off the path, along the normal, and across it on the outside of the bend.
        tangent = dp / np.linalg.norm(dp)
        up = normal - (normal @ tangent) * tangent      # a contour leaves the plane a little
        up /= np.linalg.norm(up)
        across = np.cross(up, tangent)
        if across @ ddp > 0:
            across = -across
        for offset in (0.002 * up, 0.002 * across):
            assert _angle(path.projector(placement)(p + offset, near=t), t) < 1e-7


@pytest.mark.parametrize("name", ["rectangle_glue", "contour_spline", "figure_eight",
                                  "contour_csv"])
def test_projection_is_exact_across_every_junction(paths, name):
    """Points on the curve just before, at and just after each junction of
    its pieces (the closing one included) project to their own theta: the
    nearest point may lie across the junction from the best table point."""
    path = paths[name]
    curve = path.curve
    for start in curve.piece_starts[:-1]:
        for ds in (-1e-3, -3e-4, -1e-5, 0.0, 1e-5, 3e-4, 1e-3):   # [m] along the curve
            t = (start + ds) % curve.length / curve.length * 2 * np.pi
            point = path.local(np.array([t])).p[0]
            assert _angle(path.project_local(point, near=t), t) < 1e-9


def _angle(a: float, b: float) -> float:
    return abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def test_projection_near_the_figure_eights_crossing_stays_on_its_branch():
    path = load_task("figure_eight").path
    theta = np.linspace(0, 2 * np.pi, 200001)
    r = np.linalg.norm(path.local(theta).p, axis=1)
    first = theta[np.argmin(np.where(theta < np.pi, r, np.inf))]
    second = theta[np.argmin(np.where(theta >= np.pi, r, np.inf))]
    crossing = path.local(np.array([first])).p[0]
    assert np.linalg.norm(crossing) < 1e-6 and _angle(first, second) > 2.5
    placement = PLACEMENTS[1]
    world = path.tcp(np.array([first]), placement).p[0]
    for branch in (first, second):
        # Walk along each branch through the crossing, each projection near the last.
        estimate = branch - 0.2
        for t in np.linspace(branch - 0.2, branch + 0.2, 81):
            point = path.tcp(np.array([t]), placement).p[0]
            estimate = path.projector(placement)(point, near=estimate)
            assert _angle(estimate, t) < 1e-9
        assert _angle(path.projector(placement)(world, near=branch + 0.01), branch) < 1e-6
    assert NEAR_WINDOW < _angle(first, second)


def test_beta_turns_the_shape_in_its_plane():
    circle = load_task("circle_r15").path
    rectangle = load_task("rectangle_glue").path
    theta = np.linspace(0, 2 * np.pi, 50)
    base = Placement(alpha=0.6, gamma=0.2, x_c=0.7, z_c=0.4)
    turned = Placement(alpha=0.6, beta=0.9, gamma=0.2, x_c=0.7, z_c=0.4)
    # A circle: beta only shifts the phase.
    assert circle.tcp(theta, turned).p == pytest.approx(circle.tcp(theta + 0.9, base).p)
    # A rectangle: the point (x, y) of the shape goes to (x cos b - y sin b, x sin b + y cos b).
    R = Placement(beta=math.pi / 2).rotation()
    assert R == pytest.approx(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]), abs=1e-15)
    R = turned.rotation()
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-15) and np.linalg.det(R) == pytest.approx(1)
    local = rectangle.local(theta).p
    c, s = math.cos(0.9), math.sin(0.9)
    spun = np.stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1],
                     local[:, 2]], axis=1)
    assert rectangle.tcp(theta, turned).p == pytest.approx(
        spun @ base.rotation().T + base.centre(), abs=1e-14)


def test_polygon_moves_are_edges_and_corner_biarcs_within_tolerance():
    """rectangle_glue at 0.5 mm: each corner two biarcs (four MoveC), every arc
    within 0.5 mm of the blend, and each biarc tangent to the blend at both
    ends (a tighter tolerance takes more biarcs, and tighter still, chords)."""
    from irb_drake.planning.problem.paths import MoveKind, circle_through
    path = load_task("rectangle_glue").path
    moves = path.moves(0.5e-3)
    assert [m.kind.value for m in moves] == ["MoveL", "MoveC", "MoveC", "MoveC", "MoveC"] * 4
    assert moves[-1].to == pytest.approx(path.local(np.array([0.0])).p[0], abs=1e-12)
    dense = path.local(np.linspace(0, 2 * np.pi, 200001)).p
    start = moves[-1].to
    for move in moves:
        if move.kind is MoveKind.CIRCULAR:
            centre, radius, normal = circle_through(start, move.via, move.to)
            for t in np.linspace(0.0, 1.0, 9):   # points of the arc: near the path
                u = (1 - t) * (start - centre) + t * (move.to - centre)
                point = centre + radius * u / np.linalg.norm(u)
                assert np.min(np.linalg.norm(dense - point, axis=1)) <= 0.5e-3 + 1e-5
        start = move.to
    finer = path.moves(0.05e-3)
    assert sum(m.kind is MoveKind.CIRCULAR for m in finer) > 16
    strict = path.moves(1e-7)
    assert all(m.kind.value == "MoveL" for m in strict)
    # A spline: MoveL chords whose middles stay within the tolerance of the path.
    spline = load_task("figure_eight").path
    chords = spline.moves(0.5e-3)
    assert {m.kind.value for m in chords} == {"MoveL"}
    ends = np.array([0.0] + [m.theta for m in chords])
    points = spline.local(ends).p
    middles = spline.local(0.5 * (ends[:-1] + ends[1:])).p
    sagitta = np.linalg.norm(middles - 0.5 * (points[:-1] + points[1:]), axis=1)
    assert 0.25e-3 < sagitta.max() <= 0.5e-3


# ------------------------------------------------------------------ bad input


def _task_with_path(tmp_path, path: dict) -> str:
    raw = yaml.safe_load((TASKS_DIR / "circle_r15.yaml").read_text())
    raw["path"] = path
    file = tmp_path / "task.yaml"
    file.write_text(yaml.safe_dump(raw))
    return str(file)


SQUARE = [[0.0, 0.0], [200.0, 0.0], [200.0, 200.0], [0.0, 200.0]]
BAD_PATHS = {
    "two vertices": ({"kind": "rounded_polygon", "vertices_mm": SQUARE[:2],
                      "corner_radius_mm": 10.0}, "path.vertices_mm: needs at least 3 points"),
    "corner radius too large": ({"kind": "rounded_polygon", "vertices_mm": SQUARE,
                                 "corner_radius_mm": 101.0}, "path.corner_radius_mm: 101 mm"),
    "repeated vertex": ({"kind": "rounded_polygon", "corner_radius_mm": 10.0,
                         "vertices_mm": SQUARE[:2] + [[200.0, 0.0]] + SQUARE[2:]},
                        "path.vertices_mm: points 1 and 2 are the same point"),
    "non-finite waypoint": ({"kind": "spline", "waypoints_mm": [[0, 0], [100, float("nan")],
                                                                [0, 100]]},
                            "path.waypoints_mm[1]: must be finite"),
    "self-intersecting polygon": ({"kind": "rounded_polygon", "corner_radius_mm": 10.0,
                                   "vertices_mm": [[0, 0], [200, 200], [200, 0], [0, 200]]},
                                  "path.vertices_mm: the polygon crosses itself"),
    "field of another kind": ({"kind": "circle", "radius_mm": 150.0, "vertices_mm": SQUARE},
                              "path.vertices_mm: not a field of kind circle"),
    "missing field": ({"kind": "spline"}, "path.waypoints_mm: missing"),
    "unknown kind": ({"kind": "ellipse", "radius_mm": 1.0}, "path.kind: must be one of"),
    "zero corner radius": ({"kind": "rounded_polygon", "vertices_mm": SQUARE,
                            "corner_radius_mm": 0.0}, "path.corner_radius_mm: must be"),
    "collinear vertex": ({"kind": "rounded_polygon", "corner_radius_mm": 10.0,
                          "vertices_mm": [[0, 0], [100, 0], [200, 0], [100, 100]]},
                         "path.vertices_mm[1]: lies on the line"),
}


@pytest.mark.parametrize("case", sorted(BAD_PATHS))
def test_bad_path_is_one_line_naming_the_field(tmp_path, case):
    path, expected = BAD_PATHS[case]
    with pytest.raises(TaskError) as error:
        load_task(_task_with_path(tmp_path, path))
    message = str(error.value)
    assert expected in message and "\n" not in message, message


def test_bad_contour_files(tmp_path):
    points = _ellipse(60)

    def load(file, tolerance=0.2):
        return load_task(_task_with_path(tmp_path, {"kind": "contour_csv", "file": file,
                                                    "tolerance_mm": tolerance}))

    open_loop = _write_csv(tmp_path, points, close=False)
    with pytest.raises(TaskError, match=r"path\.file: .*the loop does not close: the last row "
                                        r"is [0-9.]+ mm from the first"):
        load(open_loop)
    with pytest.raises(TaskError, match=r"path\.file: .*file not found"):
        load("absent.csv")
    (tmp_path / "words.csv").write_text("x,y,z\n1,2,3\n4,five,6\n")
    with pytest.raises(TaskError, match=r"path\.file: .*row 3 is not three numbers"):
        load("words.csv")
    repeated = np.vstack([points[:5], points[4:]])
    with pytest.raises(TaskError, match=r"path\.file: .*points 4 and 5 are the same point"):
        load(_write_csv(tmp_path, repeated))
    with pytest.raises(TaskError, match=r"path\.tolerance_mm: must be"):
        load(_write_csv(tmp_path, points), tolerance=0.0)
    # A relative file name is read from the task file's folder.
    assert isinstance(load(_write_csv(tmp_path, points)).path, Contour)
    assert isinstance(load("edge.csv").path, Contour)


def test_every_shipped_path_record_reloads_to_the_same_path(tmp_path):
    for name in ("circle_r15", "rectangle_glue", "contour_spline", "figure_eight"):
        task = load_task(name)
        record = task.path_record
        again = load_task(_task_with_path(tmp_path, record)).path
        theta = np.linspace(0, 2 * np.pi, 37)
        assert again.local(theta).p == pytest.approx(task.path.local(theta).p, abs=1e-12)
    assert isinstance(load_task("rectangle_glue").path, RoundedPolygon)


def test_placement_rotation_is_the_three_turns_with_their_derivatives():
    """R = R_x(gamma) R_y(-alpha) R_z(beta), built here from elementary
    rotations; with the angles as Duals, d R / d angle equals central
    differences of the float rotation."""
    from irb_drake.robot import dual

    def turn(axis, t):
        c, s = math.cos(t), math.sin(t)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]    # the plane the turn about ``axis`` acts in
        R = np.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    alpha, beta, gamma = 1.1, 0.7, 0.3
    expected = turn(0, gamma) @ turn(1, -alpha) @ turn(2, beta)
    assert Placement(alpha=alpha, beta=beta, gamma=gamma).rotation() == \
        pytest.approx(expected, abs=1e-15)
    seeded = dual.Dual.seed([alpha, beta, gamma, 0.4])
    R = Placement(alpha=seeded[0], beta=seeded[1], gamma=seeded[2], x_c=seeded[3]).rotation()
    assert R.value == pytest.approx(expected, abs=1e-15)
    h = 1e-6
    for k, name in enumerate(("alpha", "beta", "gamma")):
        values = {"alpha": alpha, "beta": beta, "gamma": gamma}
        up, down = dict(values), dict(values)
        up[name] += h
        down[name] -= h
        fd = (Placement(**up).rotation() - Placement(**down).rotation()) / (2 * h)
        assert R.grad[..., k] == pytest.approx(fd, abs=1e-9)
    assert np.all(R.grad[..., 3] == 0.0)
    # One angle a Dual, the others floats.
    tilted = Placement(alpha=dual.Dual.seed([alpha])[0], beta=beta, gamma=gamma).rotation()
    assert tilted.grad[..., 0] == pytest.approx(R.grad[..., 0], abs=1e-15)


def test_a_batch_of_placements_puts_the_path_where_each_placement_alone_does():
    """place() of M placements at once (the screening's batch: arrays for the
    free fields, floats for the fixed) equals place() of each one alone, with
    an angle free and with only the centre free."""
    local = load_task("circle_r15").path.local(np.linspace(0.0, 2 * np.pi, 7, endpoint=False))
    x_c = np.array([0.5, 0.8, 1.1])
    for angle in (np.array([0.0, 0.4, 1.2]), 0.4):
        alpha = np.broadcast_to(angle, 3)
        batch = place(local, Placement(alpha=angle, beta=0.3, gamma=-0.2, x_c=x_c, z_c=0.25))
        for m in range(3):
            alone = place(local, Placement(alpha=alpha[m], beta=0.3, gamma=-0.2, x_c=x_c[m],
                                           z_c=0.25))
            for field in ("p", "dp", "ddp", "dddp", "ddddp"):
                assert getattr(batch, field).shape == (3, 7, 3)
                assert getattr(batch, field)[m] == pytest.approx(getattr(alone, field),
                                                                 abs=1e-15)


@pytest.mark.parametrize("reverse", [False, True])
def test_a_bead_on_a_part_is_its_path_turned_moved_and_run_either_way(paths, reverse):
    """OnPart: the inner path turned 30 deg about the normal and moved 40, -25
    mm in the plane, forward or reversed. Its derivatives are finite
    differences of its own points, its points are the inner's moved rigidly
    (reversed: at 2 pi - theta, from the same start), length and curvature
    are the inner's, projection recovers theta, and its moves run from the
    start back to it along the moved path (reversed: the same total length)."""
    from irb_drake.planning.problem.paths import OnPart
    inner = paths["rectangle_glue"]
    bead = OnPart(inner, offset=np.array([0.04, -0.025]), turn=np.radians(30), reverse=reverse)
    theta = _away_from_joints(inner, 40)
    h = 1e-5
    centre, ahead, behind = (bead.local(theta + d) for d in (0.0, h, -h))
    for lower, higher in (("p", "dp"), ("dp", "ddp"), ("ddp", "dddp"), ("dddp", "ddddp")):
        fd = (getattr(ahead, lower) - getattr(behind, lower)) / (2 * h)
        scale = max(1.0, np.abs(getattr(centre, higher)).max())
        assert getattr(centre, higher) == pytest.approx(fd, abs=1e-7 * scale)
    c, s = math.cos(np.radians(30)), math.sin(np.radians(30))
    moved = inner.local(2 * np.pi - theta if reverse else theta).p @ np.array(
        [[c, s, 0], [-s, c, 0], [0, 0, 1]]) + np.array([0.04, -0.025, 0.0])
    np.testing.assert_allclose(centre.p, moved, atol=1e-15)
    start = bead.local(np.array([0.0])).p[0]
    np.testing.assert_allclose(start, OnPart(inner, [0.04, -0.025], np.radians(30)).local(
        np.array([0.0])).p[0], atol=1e-15)
    assert bead.length() == inner.length()
    np.testing.assert_allclose(bead.curvature(theta), inner.curvature(
        2 * np.pi - theta if reverse else theta), rtol=1e-12)
    for t, p in zip(theta, centre.p):
        assert bead.project_local(p) == pytest.approx(t, abs=1e-9)
        assert bead.project_local(p, near=t) == pytest.approx(t, abs=1e-9)
    moves = bead.moves(0.5e-3)
    assert moves[-1].to == pytest.approx(start, abs=1e-12)
    dense = bead.local(np.linspace(0, 2 * np.pi, 20001)).p
    for m in moves:   # on the path, or a biarc's joint within the tolerance of it
        assert np.min(np.linalg.norm(dense - m.to, axis=1)) <= 0.5e-3
        assert np.linalg.norm(bead.local(np.array([m.theta])).p[0] - m.to) <= 0.5e-3 + 1e-9
    lengths = []
    for run in (moves, OnPart(inner, [0.04, -0.025], np.radians(30)).moves(0.5e-3)):
        here, total = start, 0.0
        for m in run:
            total, here = total + m.length(here), m.to
        lengths.append(total)
    assert lengths[0] == pytest.approx(lengths[1], rel=1e-12)
