"""Pure pursuit (§2.5) and the reference paths, without ROS."""

import math

import numpy as np
import pytest

from fish_control import paths
from fish_control.pure_pursuit import PurePursuit, wrap_angle


def test_wrap_angle_maps_into_half_open_interval():
    a = np.array([-math.pi, math.pi, 3 * math.pi, -3.5 * math.pi, 0.1])
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))


def test_target_is_first_point_beyond_sight_horizon_and_never_goes_back():
    pp = PurePursuit(paths.line(length=100.0, spacing=1.0), sight_horizon=10.0)
    r = pp.update(0.0, 0.0, 0.0)
    assert r.target_index == 10 and r.target_point == (10.0, 0.0)
    assert r.heading_error == pytest.approx(0.0)
    r2 = pp.update(-20.0, 0.0, 0.0)  # the pursuer moved back: the target stays
    assert r2.target_index == 10


def test_heading_error_and_cross_track_sign_left_of_path():
    pp = PurePursuit(paths.line(length=100.0, spacing=1.0), sight_horizon=10.0)
    r = pp.update(0.0, 3.0, 0.2)  # 3 BL left of the line, nose turned left
    assert r.cross_track_error == pytest.approx(3.0)
    assert r.target_heading < 0.0  # the pursuit vector points back down to the line
    assert r.heading_error == pytest.approx(wrap_angle(r.target_heading - 0.2))
    r = PurePursuit(paths.line(), 10.0).update(5.0, -2.0, 0.0)
    assert r.cross_track_error == pytest.approx(-2.0)


def test_progress_and_piecewise_constant_speed_along_line():
    path = paths.line(length=100.0, speeds=(1.0, 2.0), spacing=1.0)
    pp = PurePursuit(path, 10.0)
    seen = {}
    for x in np.arange(0.0, 95.5, 0.5):  # the pursuer moves along the line
        seen[float(x)] = pp.update(float(x), 0.5, 0.0)
    assert seen[30.0].progress == pytest.approx(30.0) and seen[30.0].target_speed == 1.0
    assert seen[70.0].progress == pytest.approx(70.0) and seen[70.0].target_speed == 2.0
    assert not seen[70.0].path_complete
    r = seen[95.0]
    assert r.path_complete and r.target_index == len(path.points) - 1


def test_circle_progress_is_not_short_cut_at_the_closing_point():
    path = paths.circle(radius=20.0)
    pp = PurePursuit(path, 10.0)
    # Walk the pursuer along the circle: progress must increase monotonically to the full length.
    last = -1.0
    for phi in np.linspace(0.0, 2 * math.pi * 0.98, 200):
        r = pp.update(20.0 * math.sin(phi), 20.0 * (1 - math.cos(phi)), phi)
        assert r.progress >= last - 1e-9
        assert abs(r.cross_track_error) < 0.05
        last = r.progress
    assert last > 0.95 * path.length


def test_pursuit_of_a_point_on_circle_sees_the_centre_on_its_left():
    pp = PurePursuit(paths.circle(radius=20.0), 10.0)
    r = pp.update(0.0, 0.0, 0.0)
    # target on the counter-clockwise circle ahead: to the left of +x
    assert 0.0 < r.target_heading < math.pi / 2
    inside = PurePursuit(paths.circle(radius=20.0), 10.0).update(0.0, 1.0, 0.0)
    assert inside.cross_track_error > 0.0  # the centre (0, 20) is left of the path's direction


@pytest.mark.parametrize(
    "points, why",
    [
        (np.zeros((0, 2)), "empty"),
        (np.array([[1.0, 2.0]]), "one point"),
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), "not finite"),
        (np.array([[1.0, 1.0], [1.0, 1.0]]), "zero length"),
    ],
)
def test_bad_paths_are_refused_with_a_reason(points, why):
    assert why in paths.path_problem(points)
    with pytest.raises(ValueError, match=why):
        paths.RefPath(points, np.ones(len(points)))


def test_non_finite_pose_is_refused():
    pp = PurePursuit(paths.line(), 10.0)
    with pytest.raises(ValueError, match="finite"):
        pp.update(float("nan"), 0.0, 0.0)
    with pytest.raises(ValueError, match="sight_horizon"):
        PurePursuit(paths.line(), 0.0)


def test_path_files_round_trip_csv_and_yaml(tmp_path):
    path = paths.sinusoid(length=50.0)
    f = tmp_path / "s.csv"
    paths.save_csv(path, f)
    back = paths.load(f)
    assert np.allclose(back.points, path.points) and np.allclose(back.speeds, path.speeds)
    y = tmp_path / "p.yaml"
    y.write_text("points: [[0, 0], [5, 0], [5, 5]]\nspeeds: 1.5\n")
    p = paths.load(y)
    assert p.length == pytest.approx(10.0) and np.all(p.speeds == 1.5)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,speed\n0,0,1\n")
    with pytest.raises(ValueError, match="one point"):
        paths.load(bad)
    with pytest.raises(ValueError, match="does not exist"):
        paths.load(tmp_path / "missing.csv")


def test_builtin_paths_have_a_speed_change_midway():
    for name in ("line", "sinusoid", "circle"):
        p = paths.builtin(name)
        assert len(np.unique(p.speeds)) == 2
        s = p.arc_length
        change = s[np.flatnonzero(np.diff(p.speeds))[0] + 1]
        assert change == pytest.approx(0.5 * p.length, rel=0.02)
    with pytest.raises(ValueError, match="unknown path"):
        paths.builtin("spiral")


@pytest.mark.parametrize(
    "x, y", [(1.7e308, 1.7e308), (-1.7e308, 1.7e308), (math.inf, 0.0), (0.0, -math.inf), (math.nan, 0.0)]
)
def test_a_pose_whose_distances_overflow_is_refused_and_the_target_kept(x, y):
    pp = PurePursuit(paths.RefPath(np.array([[0.0, 0.0], [5.0, 5.0], [10.0, 0.0]]), np.ones(3)), 1.0)
    pp.update(4.5, 4.5, 0.0)
    before = pp.index
    with pytest.raises(ValueError):
        pp.update(x, y, 0.0)
    assert pp.index == before
    r = pp.update(4.5, 4.5, 0.0)
    assert r.target_index == before and math.isfinite(r.cross_track_error)


@pytest.mark.parametrize("x, y", [(1e308, 0.0), (1e308, 1e308), (-1e308, 1e308), (1e300, -1e300)])
def test_a_far_but_representable_pose_gives_finite_fields(x, y):
    # The projection used to overflow (squared lengths) into inf or NaN cross-track errors here.
    pp = PurePursuit(paths.RefPath(np.array([[0.0, 0.0], [5.0, 5.0], [10.0, 0.0]]), np.ones(3)), 1.0)
    r = pp.update(x, y, 0.0)
    values = (r.target_heading, r.heading_error, r.target_speed, r.progress, r.cross_track_error, *r.target_point)
    assert all(math.isfinite(v) for v in values)
    assert abs(r.cross_track_error) == pytest.approx(math.hypot(x, y), rel=1e-6)
