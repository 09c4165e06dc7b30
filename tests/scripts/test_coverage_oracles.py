"""scripts/coverage_oracles.py: the landmarks' bounds and the turned-landmarks generator."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
from coverage_oracles import half_rotation, oracles, rotate_onto, rotation_onto  # noqa: E402


def turn(X, angle):
    c, s = np.cos(angle), np.sin(angle)
    return X @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T


def write_obj(path, X):
    with open(path, "w") as f:
        for x in X:
            f.write("v %.17g %.17g %.17g\n" % tuple(x))


def test_rotate_onto_recovers_a_turn_and_keeps_the_centroid():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(30, 3))
    T = turn(X, 0.8) + [1.0, 2.0, 3.0]
    Y = rotate_onto(X, T)
    assert np.allclose(Y.mean(0), X.mean(0), atol=1e-12)
    assert np.allclose(Y - Y.mean(0), T - T.mean(0), atol=1e-12)
    mirror = X * [-1, 1, 1]  # no rotation reaches a mirror image
    assert not np.allclose(rotate_onto(X, mirror) - X.mean(0), mirror - mirror.mean(0), atol=1e-3)


def test_turned_landmarks_cover_an_articulation_in_the_other_landmarks_orientation(tmp_path):
    rng = np.random.default_rng(2)
    A = rng.normal(size=(40, 3))
    B = A + 0.3 * rng.normal(size=(40, 3))  # another articulation
    B = turn(B, 1.2)  # in another orientation
    os.makedirs(tmp_path / "landmarks")
    os.makedirs(tmp_path / "holdout")
    write_obj(tmp_path / "landmarks" / "0.obj", A)
    write_obj(tmp_path / "landmarks" / "1.obj", B)
    write_obj(tmp_path / "holdout" / "0.obj", rotate_onto(A, B))  # A's pose, B's orientation
    landmarks, _, _, turned, _, mirrored = oracles(str(tmp_path))
    assert mirrored is None  # no GLASS run with mirror images
    assert turned < 1e-9  # the holdout is one of the turned landmarks
    assert landmarks > 0.05


def test_half_rotation_squares_to_the_rotation_even_at_a_half_turn():
    rng = np.random.default_rng(3)
    for angle in (0.0, 0.7, 2.5, np.pi):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
        S = half_rotation(R)
        assert np.allclose(S @ S, R, atol=1e-9), angle
        assert np.allclose(S.T @ S, np.eye(3), atol=1e-12)
        assert np.isclose(np.trace(S), 1 + 2 * np.cos(angle / 2), atol=1e-9)


def test_turned_halfway_covers_an_orientation_between_two_landmarks(tmp_path):
    rng = np.random.default_rng(4)
    A = rng.normal(size=(40, 3))
    B = turn(A + 0.3 * rng.normal(size=(40, 3)), 1.2)  # another articulation and orientation
    os.makedirs(tmp_path / "landmarks")
    os.makedirs(tmp_path / "holdout")
    write_obj(tmp_path / "landmarks" / "0.obj", A)
    write_obj(tmp_path / "landmarks" / "1.obj", B)
    # A's pose halfway between its own orientation and B's.
    Q = rotation_onto(A, B)
    c = A.mean(0)
    write_obj(tmp_path / "holdout" / "0.obj", (A - c) @ half_rotation(Q).T + c)
    _, _, _, turned, halfway, _ = oracles(str(tmp_path))
    assert halfway < 1e-9  # the holdout is one of the halfway turns
    assert turned > 0.05  # and none of the landmarks' own orientations


def test_turned_mirrors_cover_a_mirrored_pose_in_another_landmarks_orientation(tmp_path):
    rng = np.random.default_rng(5)
    A = rng.normal(size=(40, 3))
    B = turn(A + 0.3 * rng.normal(size=(40, 3)), 1.2)
    mirror = A * [1, -1, 1]  # stands in for the run's mirror image of A
    for d in ("landmarks", "holdout", "methods/glass/run/shapes"):
        os.makedirs(tmp_path / d)
    write_obj(tmp_path / "landmarks" / "0.obj", A)
    write_obj(tmp_path / "landmarks" / "1.obj", B)
    run = tmp_path / "methods" / "glass" / "run"
    for i, X in enumerate([A, B, mirror, B * [1, -1, 1]]):
        write_obj(run / "shapes" / ("%06d.obj" % i), X)
    write_obj(tmp_path / "holdout" / "0.obj", rotate_onto(mirror, B))  # in B's orientation
    # Without the listing the run's extra landmarks are not mirror images.
    assert oracles(str(tmp_path))[5] is None
    (run / "landmarks.txt").write_text(
        "# landmark id, source file\n0 a.obj\n1 b.obj\n2 mirror of a.obj\n3 mirror of b.obj\n")
    _, _, _, turned, _, mirrored = oracles(str(tmp_path))
    assert mirrored < 1e-9  # the holdout is A's mirror image turned onto B
    assert turned > 0.05
