"""The per-frame step and the pipelined analysis on a real video."""

import threading

import numpy as np
import pytest

from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH, load_default_sets
from emotional_avatar.animation.displacements import read_document
from emotional_avatar.animation.driver import AvatarDriver, DriveSettings
from emotional_avatar.animation.pipeline import analyze_stream
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.capture import open_source
from emotional_avatar.errors import AvatarError
from emotional_avatar.expression.analyzer import ExpressionAnalyzer
from testdata import shared

SMILE = ("video", "smile_neutral_640x360.mp4")


@pytest.fixture(scope="module")
def smile_analyses():
    """(frame index, analysis, analyzer neutral landmarks) for every frame of the smile video."""
    analyzer = ExpressionAnalyzer()
    out = [(f.index, a) for f, a in analyze_stream(open_source(str(shared(*SMILE))), analyzer)]
    return out, analyzer.neutral.landmarks


def _driver(settings=None):
    head = load_default_avatar().head
    handles = np.array(read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"])
    _, details = load_default_sets()
    return AvatarDriver(head.vertices[handles], details, settings)


def test_stream_keeps_order_and_every_frame(smile_analyses):
    frames, _ = smile_analyses
    assert [i for i, _ in frames] == list(range(72))
    assert all(a.face_found for _, a in frames)


def test_happy_key_follows_the_smile(smile_analyses):
    frames, neutral = smile_analyses
    driver = _driver(DriveSettings(smoothing=0.3))
    driver.set_user_neutral(neutral)
    happy = np.array([driver.step(a).values["EA happy"] for _, a in frames])
    # the man smiles in the middle of the clip (frames ~25-50, labelled in bench/labels) and not at the start
    assert happy[:10].max() < 0.2
    assert happy[30:45].mean() > 0.5
    assert happy[30:45].mean() > 3 * happy[:10].mean() + 0.3


def test_first_frame_is_not_faded_in(smile_analyses):
    # a bake that starts on a smile keys the smile on its first frame: smoothing damps jitter, it does not
    # fade in from neutral; from the second frame on it smooths as before
    frames, neutral = smile_analyses
    smooth, raw = _driver(DriveSettings(smoothing=0.5)), _driver(DriveSettings(smoothing=0.0))
    for driver in (smooth, raw):
        driver.set_user_neutral(neutral)
    first = frames[35][1]
    target = raw.step(first).values["EA happy"]
    assert target > 0.5
    assert smooth.step(first).values["EA happy"] == pytest.approx(target)
    blank = ExpressionAnalyzer().analyze(np.zeros((360, 640, 3), np.uint8))
    half = smooth.step(blank).values["EA happy"]
    assert half == pytest.approx(0.5 * target)


def test_live_motion_and_details(smile_analyses):
    frames, neutral = smile_analyses
    driver = _driver(DriveSettings(mirror_mix=1.0))
    driver.set_user_neutral(neutral)
    outputs = [driver.step(a) for _, a in frames]
    motion = np.array([np.linalg.norm(o.live_handles, axis=1).mean() for o in outputs])
    assert motion[0] < 1e-6                                   # frame 0 is the neutral itself
    assert motion[30:45].mean() > 3 * motion[1:10].mean()    # the smile moves the handles
    # mirror only: the emphasised keys are silent and the live key is fully on
    assert all(o.values["EA happy"] == 0 and o.values["EA live"] == 1.0 for o in outputs)
    quats = np.array([o.head_quaternion for o in outputs])
    assert np.allclose(np.linalg.norm(quats, axis=1), 1) and quats[:, 0].min() > np.cos(np.radians(15) / 2)


def test_no_face_relaxes_to_neutral(smile_analyses):
    frames, neutral = smile_analyses
    driver = _driver(DriveSettings(smoothing=0.5))
    driver.set_user_neutral(neutral)
    for _, a in frames[30:40]:
        driver.step(a)
    before = driver.step(frames[40][1]).values["EA happy"]
    blank = ExpressionAnalyzer().analyze(np.zeros((360, 640, 3), np.uint8))
    assert not blank.face_found
    for _ in range(10):
        out = driver.step(blank)
    assert out.live_handles is None and out.head_quaternion is None and not out.face_found
    assert out.values["EA happy"] < 0.01 * before + 1e-6


def test_stream_errors_reach_the_caller_and_release_the_source(tmp_path):
    class Failing:
        released = False

        def __init__(self):
            self.n = 0

        def read(self):
            self.n += 1
            if self.n > 3:
                raise OSError("camera unplugged")
            from emotional_avatar.capture import Frame
            return Frame(np.zeros((32, 32, 3), np.uint8), self.n / 30, self.n)

        def release(self):
            Failing.released = True

    class Echo:
        def analyze(self, rgb, time, index):
            return index

    source = Failing()
    with pytest.raises(AvatarError, match="camera unplugged"):
        list(analyze_stream(source, Echo()))
    assert Failing.released
    # cancelling stops the worker; the generator ends without hanging
    cancel = threading.Event()
    source = Failing()
    stream = analyze_stream(source, Echo(), cancel)
    next(stream)
    cancel.set()
    stream.close()
    assert Failing.released


def test_a_stream_that_ends_normally_leaves_the_callers_cancel_event_clear():
    """The bake reads its cancel event after the stream: a normal end must not look like a cancel."""
    from emotional_avatar.capture import Frame

    class Three:
        def __init__(self):
            self.n = 0

        def read(self):
            self.n += 1
            return Frame(np.zeros((8, 8, 3), np.uint8), self.n / 30, self.n) if self.n <= 3 else None

        def release(self):
            pass

    class Echo:
        def analyze(self, rgb, time, index):
            return index

    cancel = threading.Event()
    assert [a for _, a in analyze_stream(Three(), Echo(), cancel)] == [1, 2, 3]
    assert not cancel.is_set()


def test_a_partly_hidden_face_holds_the_live_shape_and_details(smile_analyses):
    import dataclasses

    frames, neutral = smile_analyses
    driver = _driver(DriveSettings(mirror_mix=0.5, detail_weights={"mouth_open": 1.0, "brow_narrow": 1.0}))
    driver.set_user_neutral(neutral)
    seen = driver.step(frames[40][1])
    hidden = dataclasses.replace(frames[5][1], visibility=0.01)    # a neutral frame, flagged as occluded
    assert hidden.low_confidence and not frames[5][1].low_confidence
    held = driver.step(hidden)
    assert held.face_found and held.live_handles is None and held.head_quaternion is not None
    details = [k for k in seen.values if k.startswith("EA detail")]
    assert details and all(held.values[k] == seen.values[k] for k in details)


def test_drive_settings_are_a_snapshot_the_worker_cannot_see_half_changed():
    """The main thread replaces the settings object; it can no longer change a field under a running step."""
    import dataclasses

    from emotional_avatar.animation.driver import DriveSettings

    settings = DriveSettings(gain=1.0, mirror_mix=0.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.gain = 2.0
    newer = dataclasses.replace(settings, gain=2.0, mirror_mix=0.7)
    assert (settings.gain, settings.mirror_mix) == (1.0, 0.2) and (newer.gain, newer.mirror_mix) == (2.0, 0.7)


def _avatar_patterns():
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.animation.patterns import DETAIL_KEYS, avatar_patterns

    head = load_default_avatar().head
    handles = head.vertices[np.array(read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"])]
    patterns = avatar_patterns(expression_library(), handles)
    name_of = {key: name for name, key in DETAIL_KEYS.items()}
    details = {name_of[k]: p for k, p in patterns.items() if k in name_of}
    expressions = {k: p for k, p in patterns.items() if k not in name_of}
    return handles, details, expressions


def test_details_are_what_the_expressions_do_not_explain():
    """The detail fit reads each detail's own pattern as itself, and an expression's own motion as no detail
    (projected on the details alone, anger's peak counted 1.6 brow narrowings on top of the angry key)."""
    handles, details, expressions = _avatar_patterns()
    keys, rows = AvatarDriver._detail_fit(details, expressions)
    for i, name in enumerate(keys.values()):
        assert rows @ details[name].ravel() == pytest.approx(np.eye(len(keys))[i], abs=1e-6)
    for pattern in expressions.values():
        assert np.abs(rows @ pattern.ravel()).max() < 1e-6
    alone_keys, alone = AvatarDriver._detail_fit(details, {})
    brows = list(alone_keys.values()).index("brow_narrow")
    assert alone[brows] @ expressions["EA angry"].ravel() > 0.5


def test_a_grin_stays_a_grin(smile_analyses):
    """The man grins with his lips apart (frames ~25-50): the happy key carries it; the details add no
    lowered brows (anger's cue) and little jaw drop. Before the re-balance: mouth open 0.20, brows 0.23."""
    frames, neutral = smile_analyses
    handles, details, expressions = _avatar_patterns()
    driver = AvatarDriver(handles, details, DriveSettings(), expressions)
    driver.set_user_neutral(neutral)
    out = [driver.step(a).values for _, a in frames]
    happy = np.array([v["EA happy"] for v in out])
    grin = happy > 0.7
    assert grin.sum() > 30
    brows = np.array([v["EA detail brow narrow"] for v in out])
    mouth = np.array([v["EA detail mouth open"] for v in out])
    assert brows[grin].max() < 0.05
    assert mouth[grin].mean() < 0.12


def test_a_detail_keeps_its_room_on_a_neutral_face():
    """With the face read as neutral the user's own motion passes whole: a mouth opening on a neutral face
    becomes the mouth-open key (the room the expressions leave is 1 for neutral)."""
    handles, details, expressions = _avatar_patterns()
    driver = AvatarDriver(handles, details, DriveSettings(smoothing=0.0), expressions)
    assert driver._room_now() == pytest.approx([1.0, 1.0])
    driver._weights[:] = [1.0, 0.0, 0.0, 0.0]                   # happy
    room = dict(zip(driver._details.values(), driver._room_now()))
    assert room["brow_narrow"] == 0.0 and 0 < room["mouth_open"] < 0.5
