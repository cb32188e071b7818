"""Damaged calibration, binding and displacement-set files: a one-line AvatarError, never another exception.

The files are real ones the code writes (a calibration from the smile video, the eyebrow registered on the
MakeHuman head, the shipped expression sets), then mutated field by field: wrong types, strings, NaN and
Infinity, huge numbers and indices, missing keys, lists for objects, deep nesting, truncation.
"""

from __future__ import annotations

import copy
import json
import zipfile

import numpy as np
import pytest

from emotional_avatar.accessories import Binding, register_accessory
from emotional_avatar.animation.defaults import expression_library
from emotional_avatar.animation.displacements import load_sets, save_sets
from emotional_avatar.errors import AvatarError
from emotional_avatar.expression import persist
from emotional_avatar.expression.calibration import calibrate

from accessory_setup import displaced_accessory
from trackdata import SMILE, landmarks, segment_labels

DEEP = "[" * 100_000 + "]" * 100_000
VALUES = [None, "text", "1.5", [], {}, [1, 2], True, -1, 0, 2 ** 70, float("inf"), float("nan"), 1e308,
          [["a", "b"]], {"data": []}]


@pytest.fixture(scope="module")
def files(tmp_path_factory, makehuman_dir):
    folder = tmp_path_factory.mktemp("fuzz")
    marks, labels = landmarks(SMILE), segment_labels(SMILE)
    per_class = {c: marks[labels[:len(marks)] == c] for c in ("neutral", "happy")}
    classifier, report = calibrate(per_class, folds=3)
    persist.save(classifier, folder / "calibration.json", report)
    head, _, _, _, _, accessory, st = displaced_accessory(makehuman_dir, "eyebrow001", seed=1)
    binding = register_accessory(head, accessory, st=st).binding
    binding.save(folder / "binding.json")
    binding.save(folder / "binding.npz")
    library = expression_library()
    save_sets(folder / "sets.json", {k: library.sets[k] for k in ("happy", "sad")},
              {k: v for k, v in list(library.details.items())[:1]}, provenance={"how": "test"})
    return folder


def _paths(doc, prefix=()):
    """Key paths of a document's fields, down to two levels (lists are leaves)."""
    for key, value in doc.items():
        yield prefix + (key,)
        if isinstance(value, dict) and len(prefix) < 2:
            yield from _paths(value, prefix + (key,))


def _set(doc, path, value):
    target = doc
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value


def _mutants(doc, count, seed):
    """``count`` (label, text) variants of ``doc``: a field replaced by another kind of value or removed."""
    rng = np.random.default_rng(seed)
    paths = list(_paths(doc))
    out = []
    for i in range(count):
        path = paths[i % len(paths)]
        value = KeyError if rng.random() < 0.1 else VALUES[int(rng.integers(len(VALUES)))]
        mutant = copy.deepcopy(doc)
        _set(mutant, path, value)
        out.append((f"{'.'.join(map(str, path))} = {value!r}"[:80], json.dumps(mutant)))
    return out


def _loads_or_one_line(load, path, label):
    try:
        load(path)
    except AvatarError as exc:
        assert "\n" not in str(exc) and str(exc), label
        return str(exc)
    except Exception as exc:                                   # noqa: BLE001 (the point of the test)
        pytest.fail(f"{label}: {type(exc).__name__}: {exc}"[:400], pytrace=False)
    return None


def _file_faults(text: str) -> list[tuple[str, str]]:
    return [("truncated", text[: len(text) // 2]), ("empty", ""), ("a list", "[1, 2, 3]"), ("deep", DEEP),
            ("deep inside", text[:-1] + ', "x": ' + DEEP + "}"), ("garbage", "\x00\xff{]")]


def test_damaged_calibrations_give_one_line_errors(files, tmp_path):
    text = (files / "calibration.json").read_text()
    doc = json.loads(text)
    persist.load(files / "calibration.json")                   # the original loads
    cases = _mutants(json.loads(text), 40, seed=1) + _file_faults(text)
    cases += [("decision truncated", _with(text, ("check", "decision", "data"), doc["check"]["decision"]["data"][:3])),
              ("decision as strings", _with(text, ("check", "decision", "data"), ["x"] * 3)),
              ("decision as a list", _with(text, ("check", "decision"), [1.0, 2.0])),
              ("shape Infinity", _with(text, ("features", "shape"), [float("inf"), 24])),
              ("shape 2**70", _with(text, ("features", "shape"), [2 ** 70, 24])),
              ("labels nested", _with(text, ("labels",), [["happy"]] * len(doc["labels"]))),
              ("C Infinity", _with(text, ("svc", "C"), float("inf"))),
              ("schema true", _with(text, ("schema",), True))]
    for label, mutant in cases:
        path = tmp_path / "c.json"
        path.write_text(mutant)
        message = _loads_or_one_line(persist.load, path, label)
        assert message is not None or _unread_by_the_loader(label), label
    assert len(cases) >= 50


def _unread_by_the_loader(label: str) -> bool:
    """Calibration fields kept for the reader, not used to rebuild the model: the report, the class list,
    the fixed SVC settings, the arrays' dtype tags, and optional parts removed (the file loads without them)."""
    field, _, value = label.partition(" = ")
    optional = field in ("check", "appearance", "head_pose") and value == "<class 'KeyError'>"
    return (field.split(".")[0] in ("report", "classes") or field.endswith(".dtype") or optional
            or (field.startswith("svc.") and field != "svc.C"))


def test_damaged_bindings_give_one_line_errors(files, tmp_path):
    text = (files / "binding.json").read_text()
    Binding.load(files / "binding.json")
    cases = _mutants(json.loads(text), 30, seed=2) + _file_faults(text)
    must_fail = [("ks Infinity", _with(text, ("ks",), float("inf"))),
                 ("index 2**70", _with(text, ("face_vertices",), [[2 ** 70, 0, 0]])),
                 ("count Infinity", _with(text, ("n_face_vertices",), float("inf"))),
                 ("index as text", _with(text, ("accessory_vertices",), ["0"]))]
    for label, mutant in cases + must_fail:
        path = tmp_path / "b.json"
        path.write_text(mutant)
        message = _loads_or_one_line(Binding.load, path, label)
        assert message is not None or (label, mutant) in cases, label
    npz = (files / "binding.npz").read_bytes()
    for label, data in (("truncated npz", npz[: len(npz) // 2]), ("empty npz", b""), ("not a zip", b"PK\x03\x04junk")):
        path = tmp_path / "b.npz"
        path.write_bytes(data)
        assert _loads_or_one_line(Binding.load, path, label) is not None, label
    bomb = tmp_path / "bomb.npz"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("weights.npy", b"\0" * (1 << 30 | 1))
    assert "unpacks to" in _loads_or_one_line(Binding.load, bomb, "zip bomb")


def test_damaged_displacement_sets_give_one_line_errors(files, tmp_path):
    text = (files / "sets.json").read_text()
    load_sets(files / "sets.json")
    doc = json.loads(text)
    cases = _mutants(doc, 30, seed=3) + _file_faults(text)
    must_fail = [("sets as a list", _with(text, ("sets",), [1, 2])),
                 ("details as a list", _with(text, ("details",), [])),
                 ("frames as strings", _with(text, ("sets", "happy", "frames"), [[["1"] * 3] * 100] * 2)),
                 ("frames Infinity", _with(text, ("sets", "happy", "frames"), [[[float("inf")] * 3] * 100] * 2)),
                 ("one frame", _with(text, ("sets", "happy", "frames"), [[[0.0] * 3] * 100])),
                 ("unknown expression", _with(text, ("sets", "bored"), doc["sets"]["happy"]))]
    for label, mutant in cases + must_fail:
        path = tmp_path / "s.json"
        path.write_text(mutant)
        message = _loads_or_one_line(load_sets, path, label)
        assert message is not None or (label, mutant) in cases, label


def test_damaged_rig_data_gives_one_line_errors():
    """The rig set-up keeps in the .blend (a custom property holding JSON text), made for the default avatar."""
    from emotional_avatar.animation.rig import AvatarRig
    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.templates.avatar import default_handle_vertices

    head = load_default_avatar().head
    fixed = np.flatnonzero(head.vertices[:, 1] < head.vertices[:, 1].min() + 0.3)
    text = AvatarRig.create(head, default_handle_vertices(), fixed).to_json()
    AvatarRig.from_json(text).check(head)
    must_fail = [("ks Infinity", _with(text, ("ks",), float("inf"))),
                 ("handle 2**70", _with(text, ("handle_vertices",), [2 ** 70])),
                 ("n_vertices Infinity", _with(text, ("n_vertices",), float("inf"))),
                 ("pivot NaN", _with(text, ("pivot",), [0.0, float("nan"), 0.0]))]
    for label, mutant in _mutants(json.loads(text), 24, seed=4) + _file_faults(text) + must_fail:
        try:
            AvatarRig.from_json(mutant)
        except AvatarError as exc:
            assert "\n" not in str(exc), label
        except Exception as exc:                               # noqa: BLE001
            pytest.fail(f"{label}: {type(exc).__name__}: {exc}"[:400], pytrace=False)
        else:
            assert (label, mutant) not in must_fail, label


def test_ks_infinity_is_refused_on_a_binding_in_memory(files):
    binding = Binding.load(files / "binding.json")
    binding.ks = float("inf")
    with pytest.raises(AvatarError, match="finite"):
        binding.validate()


def _with(text: str, path: tuple, value) -> str:
    doc = json.loads(text)
    _set(doc, path, value)
    return json.dumps(doc)


def test_a_binding_from_text_is_bounded_too(files):
    """Bindings stored in a .blend's Text datablock come as text: the same bounds as a file."""
    text = (files / "binding.json").read_text()
    assert Binding.from_json(text).n_face_vertices == json.loads(text)["n_face_vertices"]
    for bad in (DEEP, text.replace('"ks": 0.1', '"ks": Infinity'), text[:100]):
        with pytest.raises(AvatarError):
            Binding.from_json(bad)
