"""Detector and FaceMesh on real photos: points land on faces, geometry is sensible, no-face is honest."""

from __future__ import annotations

import numpy as np
import pytest

from testdata import shared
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
    t = tracker()
    for image in (background, noise, np.ascontiguousarray(noise[::-1, ::-1]), np.zeros((480, 640, 3), np.uint8)):
        result = t.process_image(image)
        assert not result.face_found and result.landmarks is None


def test_group_photo_small_faces_are_found_by_the_tiled_search():
    t = tracker()
    group = read_rgb(shared("faces", "unlabelled", "group_bbt1.jpg"))
    assert t.detector.detect(group) == []                 # too small for the whole-image pass
    tiled = t.detector.detect_tiled(group, 384)
    assert len(tiled) >= 3
    result = t.process_image(group)
    assert result.face_found and any(_inside(result.landmarks[[ix.NOSE_TIP]], d.box).all() for d in tiled)


def test_tiny_face_keeps_its_geometry_and_a_grey_photo_works():
    import cv2

    t = tracker()
    astronaut = read_rgb(shared("faces", "unlabelled", "astronaut.png"))
    full = t.process_image(astronaut).landmarks
    canvas = np.zeros((480, 640, 3), np.uint8)
    small = cv2.resize(astronaut, None, fx=0.35, fy=0.35, interpolation=cv2.INTER_AREA)
    canvas[: small.shape[0], : small.shape[1]] = small
    tiny = t.process_image(canvas)
    assert tiny.face_found
    assert np.abs(tiny.landmarks[:, :2] - 0.35 * full[:, :2]).mean() < 2.0     # same points, 35% size
    grey = t.process_image(read_rgb(shared("faces", "labelled", "muxspace", "images", "Aaron_Eckhart_0001.jpg")))
    assert grey.face_found


def test_rolled_face_is_cropped_upright():
    import cv2

    t = tracker()
    face = read_rgb(shared("faces", "unlabelled", "single_face.jpg"))
    centre = (face.shape[1] / 2, face.shape[0] / 2)
    rolled = cv2.warpAffine(face, cv2.getRotationMatrix2D(centre, 90, 1.0), (face.shape[1], face.shape[0]))
    result = t.process_image(rolled)
    assert result.face_found
    eye_line = result.landmarks[ix.LEFT_EYE_OUTER, :2] - result.landmarks[ix.RIGHT_EYE_OUTER, :2]
    # rotated 90 degrees counter-clockwise: the eye line now points up the image
    assert abs(np.degrees(np.arctan2(eye_line[1], eye_line[0])) + 90) < 15
