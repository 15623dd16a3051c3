import numpy as np
import pytest

from wmrfil.trajectories import Circle, CsvPath, Lemniscate, Line, PathFileError, Step, trajectory_by_name

SMOOTH = [Circle(), Circle(radius=2.0, rate=0.5), Lemniscate(), Line(), Line(slope=-0.5)]


@pytest.mark.parametrize("path", SMOOTH, ids=lambda p: f"{p.name}")
def test_derivatives_match_finite_differences(path):
    t = np.linspace(0.3, 25, 400)
    h = 1e-5
    r, rp, rm = path.sample(t), path.sample(t + h), path.sample(t - h)
    assert np.allclose(r.x_ref_dot, (rp.x_ref - rm.x_ref) / (2 * h), atol=1e-6)
    assert np.allclose(r.y_ref_dot, (rp.y_ref - rm.y_ref) / (2 * h), atol=1e-6)
    assert np.allclose(r.x_ref_ddot, (rp.x_ref_dot - rm.x_ref_dot) / (2 * h), atol=1e-5)
    assert np.allclose(r.y_ref_ddot, (rp.y_ref_dot - rm.y_ref_dot) / (2 * h), atol=1e-5)


def test_paper_paths_start_where_the_paper_says():
    assert (Circle().sample(0.0).x_ref, Circle().sample(0.0).y_ref) == (1.0, 0.0)
    lem = Lemniscate().sample(np.array([0.0, np.pi]))
    assert np.allclose(lem.x_ref, [0, 0]) and np.allclose(lem.y_ref, [0, -1])
    step = Step().sample(np.array([0.0, 34.9, 35.0, 64.9, 65.0, 89.9]))
    assert step.y_ref.tolist() == [0, 0, 1, 1, -1, -1] and np.allclose(step.x_ref_dot, 1) and np.allclose(step.y_ref_dot, 0)


def test_step_derivatives_match_finite_differences_away_from_the_jumps():
    t = np.r_[np.linspace(1, 34, 50), np.linspace(36, 64, 50), np.linspace(66, 89, 50)]
    s, h = Step(), 1e-4
    assert np.allclose(s.sample(t).x_ref_dot, (s.sample(t + h).x_ref - s.sample(t - h).x_ref) / (2 * h))
    assert np.allclose(s.sample(t).y_ref_dot, (s.sample(t + h).y_ref - s.sample(t - h).y_ref) / (2 * h))


def test_csv_path_interpolates_and_derives_velocity(tmp_path):
    t = np.linspace(0, 10, 101)
    f = tmp_path / "arc.csv"
    f.write_text("t,x,y\n" + "\n".join(f"{a},{np.cos(a)},{np.sin(a)}" for a in t))
    path = trajectory_by_name(str(f))
    assert path.name == "arc" and path.default_duration == 10
    r = path.sample(np.array([2.0, 5.0]))
    assert np.allclose(r.x_ref, np.cos([2, 5]), atol=1e-4)
    assert np.allclose(r.x_ref_dot, -np.sin([2, 5]), atol=1e-3) and np.allclose(r.y_ref_dot, np.cos([2, 5]), atol=1e-3)
    after = path.sample(12.0)
    assert after.x_ref == pytest.approx(np.cos(10)) and after.x_ref_dot == 0


@pytest.mark.parametrize("content, expected", [
    ("", "empty file"),
    ("a,b,c\n1,2,3\n", ":1: header must name"),
    ("t,x,y\n0,0,0\n1,zero,0\n", ":3: not a number"),
    ("t,x,y\n0,0,0\n1,1\n", ":3: expected 3 columns"),
    ("t,x,y\n0,0,0\n2,1,1\n1,2,2\n", ":4: time 1 does not increase"),
    ("t,x,y\n0,0,0\n1,nan,0\n", ":3: values must be finite"),
    ("t,x,y\n0,0,0\n", "at least 2 rows"),
])
def test_malformed_csv_names_file_and_line(tmp_path, content, expected):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(PathFileError, match=expected) as err:
        CsvPath.load(f)
    assert str(f) in str(err.value)


def test_missing_csv_and_unknown_name():
    with pytest.raises(PathFileError, match="no such file"):
        trajectory_by_name("/nonexistent/path.csv")
    with pytest.raises(PathFileError, match="unknown trajectory 'spiral'"):
        trajectory_by_name("spiral")
