"""``Trajectory.coordinates_at``: where a path puts its point at a time, computed without
numpy arrays and bit for bit what ``Trajectory.at`` (``np.interp`` per axis) gives (the
simulation's obstacles and targets move by it, so the goldens depend on every bit)."""

import numpy as np

from ehgrn.scene import Trajectory


def _interp(trajectory: Trajectory, time: float) -> np.ndarray:
    points = trajectory.points
    return np.array([np.interp(time, trajectory.times, points[:, axis]) for axis in (0, 1)])


def _coordinates(trajectory: Trajectory, time: float) -> np.ndarray:
    return np.array(trajectory.coordinates_at(time))


def _path(rng: np.random.Generator, vertices: int) -> Trajectory:
    times = np.cumsum(rng.uniform(0.01, 5.0, vertices)) - rng.uniform(0.0, 3.0)
    return Trajectory(times, rng.normal(0.0, 20.0, (vertices, 2)))


def test_random_paths_at_random_times_match_numpy_bit_for_bit():
    rng = np.random.default_rng(4)
    for _ in range(200):
        path = _path(rng, int(rng.integers(2, 7)))
        inside = rng.uniform(path.times[0], path.times[-1], 40)
        outside = [path.times[0] - 1.0, path.times[-1] + 1.0, -np.inf, np.inf]
        for time in [*inside, *outside, *path.times]:
            assert _coordinates(path, time).tobytes() == _interp(path, time).tobytes(), (path, time)


def test_a_control_steps_times_on_a_shipped_kind_of_path_match_numpy():
    path = Trajectory(np.array([0.0, 40.0]), np.array([[12.0, 12.0], [52.0, -12.0]]))
    for time in np.arange(0, 1300) * 0.05 + 0.025:
        assert _coordinates(path, time).tobytes() == _interp(path, time).tobytes()


def test_the_ends_hold_and_a_still_point_stays():
    path = Trajectory(np.array([1.0, 2.0]), np.array([[0.0, 0.0], [1.0, -1.0]]))
    assert list(path.coordinates_at(0.0)) == [0.0, 0.0]
    assert list(path.coordinates_at(1.5)) == [0.5, -0.5]
    assert list(path.coordinates_at(9.0)) == [1.0, -1.0]
    still = Trajectory(np.zeros(1), np.array([[3.0, 4.0]]))
    assert list(still.coordinates_at(7.0)) == [3.0, 4.0]
