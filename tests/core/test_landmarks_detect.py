"""Detector and FaceMesh on real photos: points land on faces, geometry is sensible, no-face is honest."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import shared
from emotional_avatar.capture.images import read_rgb
from emotional_avatar.landmarks import indices as ix
from emotional_avatar.landmarks.detector import N_ANCHORS, make_anchors
from trackdata import tracker


def test_anchors_cover_the_unit_square_in_model_order():
    anchors = make_anchors()
    assert anchors.shape == (N_ANCHORS, 2)
    assert anchors.min() > 0 and anchors.max() < 1
    assert np.allclose(anchors[0], [0.5 / 16, 0.5 / 16]) and np.allclose(anchors[1], anchors[0])
    assert np.allclose(anchors[512], [0.5 / 8, 0.5 / 8])


def _inside(points, box, margin=0.0):
    w, h = box[2] - box[0], box[3] - box[1]
    return ((points[:, 0] >= box[0] - margin * w) & (points[:, 0] <= box[2] + margin * w)
            & (points[:, 1] >= box[1] - margin * h) & (points[:, 1] <= box[3] + margin * h))


@pytest.mark.parametrize("path", [("faces", "unlabelled", "astronaut.png"), ("faces", "unlabelled", "single_face.jpg"),
                                  ("faces", "labelled", "faceapi", "happy.jpg"),
                                  ("faces", "labelled", "pyfeat", "surprised.jpg")])
def test_landmarks_land_on_the_detected_face(path):
    rgb = read_rgb(shared(*path))
    t = tracker()
    detections = t.detector.detect(rgb)
    assert len(detections) >= 1 and detections[0].score > 0.7
    result = t.process_image(rgb)
    # the followed face is the largest detection FaceMesh confirms (happy.jpg has a larger false box)
    face = next(d for d in sorted(detections, key=lambda d: -d.area) if _inside(result.landmarks[[1]], d.box).all())
    box = face.box
    assert result.face_found and result.presence > 0.9
    marks = result.landmarks
    assert marks.shape == (468, 3) and marks.dtype == np.float64
    inner = [ix.RIGHT_EYE_OUTER, ix.LEFT_EYE_OUTER, ix.RIGHT_EYE_INNER, ix.LEFT_EYE_INNER, ix.NOSE_TIP,
             ix.MOUTH_LEFT, ix.MOUTH_RIGHT, ix.UPPER_LIP_INNER]
    assert _inside(marks[inner], box).all()
    # anatomy: the subject's right eye is on the image's left; eyes above nose above mouth above chin
    assert marks[ix.RIGHT_EYE_OUTER, 0] < marks[ix.LEFT_EYE_OUTER, 0]
    eyes_y = marks[[ix.RIGHT_EYE_OUTER, ix.LEFT_EYE_OUTER], 1].mean()
    assert eyes_y < marks[ix.NOSE_TIP, 1] < marks[ix.UPPER_LIP_INNER, 1] < marks[ix.CHIN, 1]
    # the detector's eye keypoints agree with the mesh's eye centres within a fifth of the eye span
    span = np.linalg.norm(marks[ix.RIGHT_EYE_OUTER, :2] - marks[ix.LEFT_EYE_OUTER, :2])
    mesh_eye = marks[[ix.RIGHT_EYE_OUTER, ix.RIGHT_EYE_INNER], :2].mean(axis=0)
    det_eye = face.keypoints[0]
    assert np.linalg.norm(mesh_eye - det_eye) < 0.2 * span


def test_several_faces_the_largest_is_followed():
    rgb = read_rgb(shared("faces", "unlabelled", "multi_face.jpg"))
    t = tracker()
    detections = t.detector.detect(rgb)
    assert len(detections) >= 2
    largest = max(detections, key=lambda d: d.area)
    result = t.process_image(rgb)
    assert result.face_found and result.n_faces == len(detections)
    assert _inside(result.landmarks[[ix.NOSE_TIP]], largest.box).all()


def test_no_face_in_background_and_noise():
    rgb = read_rgb(shared("faces", "unlabelled", "astronaut.png"))
    background = np.ascontiguousarray(rgb[300:512, 0:200])               # flag and wall, no face
    rng = np.random.default_rng(0)
    noise = rng.integers(0, 256, size=(480, 640, 3), dtype=np.uint8)
    flipped = np.ascontiguousarray(np.flipud(rgb))[:, :, ::-1].copy()    # upside-down faces are not looked for
    t = tracker()
    for image in (background, noise, np.zeros((480, 640, 3), np.uint8)):
        result = t.process_image(image)
        assert not result.face_found and result.landmarks is None
    assert t.detector.detect(flipped) == [] or not t.process_image(flipped).face_found


def test_group_photo_and_grey_photo_do_not_crash():
    t = tracker()
    group = t.process_image(read_rgb(shared("faces", "unlabelled", "group_bbt1.jpg")))
    assert group.landmarks is None or group.landmarks.shape == (468, 3)
    grey = t.process_image(read_rgb(shared("faces", "labelled", "muxspace", "images", "Aaron_Eckhart_0001.jpg")))
    assert grey.face_found
