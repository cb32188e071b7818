"""The gaze the eyes' tracking reads on Workbench renders of the default avatar whose eyes are turned by known
angles, in a light and head pose the eyeball model's radii were not fitted on (bench/eye_renders.py's test set)."""

import sys

import numpy as np

from testdata import ROOT

sys.path.insert(0, str(ROOT / "bench"))

#: (yaw, pitch) degrees; (0, 0) first, the reference
DIRECTIONS = ((0, 0), (-15, 0), (15, 0), (0, 10), (0, -10), (0, 20), (0, -20), (-10, 12))


def test_the_gaze_reads_the_eyes_turn_in_degrees(tmp_path):
    import eye_renders
    from emotional_avatar.landmarks.eyes import measure

    view = eye_renders.View("outdoor.sl light, head 15 deg to its left", {"studio_light": "outdoor.sl"}, (15, 0),
                            DIRECTIONS)
    points = eye_renders.read_points(eye_renders.render_views([view], tmp_path, 512))
    assert all(p is not None for p in points.values())
    straight = measure(points[(view.name, 0, 0)])
    read = np.array([(measure(points[(view.name, *d)]) - straight)[:, 1:].mean(axis=0) for d in DIRECTIONS[1:]])
    truth = np.array(DIRECTIONS[1:], dtype=float)
    assert (np.sign(read[truth != 0]) == np.sign(truth[truth != 0])).all()
    # the median over the renders' turned axes (the bench reports each axis over 42 renders)
    turned = truth != 0
    errors = np.abs(read - truth)[turned]
    assert np.median(errors) < 5.0, errors
    # the eyes turned only across do not read up or down (and the other way round)
    assert np.abs(read[truth[:, 1] == 0, 1]).max() < 5.0
    assert np.abs(read[truth[:, 0] == 0, 0]).max() < 5.0
