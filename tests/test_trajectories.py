import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.trajectories import (
    SIZES,
    Circle,
    Hold,
    Line,
    Sinusoid,
    Square,
    SquareCorners,
    available_trajectories,
    make_trajectory,
)

NAMES = available_trajectories()


def test_names_cover_the_thesis_motions():
    assert NAMES == [
        "hold",
        "circle",
        "square",
        "square-corners",
        "line-vertical",
        "line-horizontal",
        "thesis-sinusoid",
    ]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("size", SIZES)
def test_velocity_is_the_derivative_of_position(name, size):
    traj = make_trajectory(name, size)
    t = np.linspace(0.013, 19.7, 397)
    h = 1e-6
    fd = (traj.sample(t + h).position - traj.sample(t - h).position) / (2 * h)
    v = traj.sample(t).velocity
    # The corner-set-point square jumps; away from its jumps the derivative is zero.
    smooth = np.linalg.norm(fd, axis=1) < 1e3
    assert smooth.mean() > 0.95
    np.testing.assert_allclose(v[smooth], fd[smooth], atol=1e-5)
    assert traj.name == name
    np.testing.assert_allclose(traj.start(), traj.sample(0.0).position[0])


@pytest.mark.parametrize("name", NAMES)
def test_nominal_size_is_inside_the_stroke_workspace(name):
    # The stroke of cylinder 3 allows delta 0.10..0.30 m: the nominal paths stay inside it.
    arm = rd.thesis_arm(delta_range=(0.10, 0.30))
    points = make_trajectory(name, "nominal").sample(np.linspace(0, 20, 401)).position
    assert arm.reachable(points).all()


@pytest.mark.parametrize("name", [n for n in NAMES if n != "hold"])
def test_stretched_is_larger_or_faster(name):
    t = np.linspace(0, 20, 2001)
    nom, big = (
        make_trajectory(name, "nominal").sample(t),
        make_trajectory(name, "stretched").sample(t),
    )
    extent = lambda s: np.ptp(s.position, axis=0).max()  # noqa: E731
    speed = lambda s: np.linalg.norm(s.velocity, axis=1).max()  # noqa: E731
    assert extent(big) > extent(nom) or speed(big) > speed(nom)


def test_stretched_paths_push_into_the_limits():
    stroke_arm = rd.thesis_arm(delta_range=(0.10, 0.30))
    t = np.linspace(0, 20, 801)
    outside = [
        name
        for name in NAMES
        if not stroke_arm.reachable(make_trajectory(name, "stretched").sample(t).position).all()
    ]
    assert len(outside) >= 4


def test_circle_hand_values():
    c = Circle((1.0, 2.0), 0.5, 4.0)
    s = c.sample([0.0, 1.0, 2.0])
    np.testing.assert_allclose(s.position, [[1.5, 2.0], [1.0, 2.5], [0.5, 2.0]], atol=1e-12)
    speed = 0.5 * 2 * math.pi / 4.0
    np.testing.assert_allclose(s.velocity, [[0, speed], [-speed, 0], [0, -speed]], atol=1e-12)


def test_square_constant_speed_and_corners():
    sq = Square((0.0, 0.0), 2.0, 8.0)
    s = sq.sample([0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 7.999])
    np.testing.assert_allclose(
        s.position[:6], [[-1, -1], [0, -1], [1, -1], [1, 0], [1, 1], [-1, 1]]
    )
    np.testing.assert_allclose(np.linalg.norm(s.velocity, axis=1), 1.0)
    corners = SquareCorners((0.0, 0.0), 2.0, 8.0).sample([0.5, 2.5, 4.5, 6.5, 8.5])
    np.testing.assert_allclose(corners.position, [[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]])
    assert not corners.velocity.any()


def test_line_and_sinusoid_hand_values():
    line = Line((1.0, 1.7), (1.0, 0.3), 10.0, "line-vertical")
    s = line.sample([0.0, 2.5, 5.0, 10.0])
    np.testing.assert_allclose(s.position[:, 1], [1.7, 1.0, 0.3, 1.7], atol=1e-12)
    np.testing.assert_allclose(s.position[:, 0], 1.0)
    sin = Sinusoid(1.2, 1.1, 0.3, 0.1).sample([0.0, 2.5])
    np.testing.assert_allclose(sin.position, [[1.2, 1.1], [1.2, 1.4]], atol=1e-12)
    np.testing.assert_allclose(sin.velocity[0], [0.0, 0.3 * 2 * math.pi * 0.1])
    h = Hold((0.5, 0.25)).sample(np.arange(3.0))
    np.testing.assert_allclose(h.position, [[0.5, 0.25]] * 3)
    assert not h.velocity.any()


@given(t=st.floats(0.0, 1e4, allow_nan=False), r=st.floats(0.01, 1.0), T=st.floats(0.5, 50.0))
@settings(max_examples=50, deadline=None)
def test_circle_stays_on_its_radius(t, r, T):
    s = Circle((1.2, 1.0), r, T).sample(t)
    assert abs(np.linalg.norm(s.position[0] - [1.2, 1.0]) - r) < 1e-9
    assert abs(np.linalg.norm(s.velocity[0]) - 2 * math.pi * r / T) < 1e-9


def test_bad_names_and_options_list_the_choices():
    with pytest.raises(UnknownChoiceError, match="circle.*hold") as info:
        make_trajectory("triangle")
    assert "square-corners" in info.value.choices
    with pytest.raises(UnknownChoiceError, match="nominal, stretched"):
        make_trajectory("circle", "huge")
    with pytest.raises(UnknownOptionError, match="radius"):
        make_trajectory("circle", colour="red")
    assert make_trajectory("circle", radius=0.2).radius == 0.2
    with pytest.raises(InvalidInputError):
        Circle((1.0, 1.0), -0.1, 1.0)
    with pytest.raises(InvalidInputError):
        Circle((1.0, 1.0), 0.1, 1.0).sample([0.0, float("nan")])
