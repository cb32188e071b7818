"""The pure parts of scripts/resolve_wheels.py, on the real manifest, pins and a real pip report.

The resolution itself needs PyPI: scripts/build_extension.py runs it (``--check``) before every build.
"""

import sys
import tomllib

import pytest

from testdata import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import resolve_wheels as rw  # noqa: E402

TARGETS = {(p, v) for p in ("linux-x64", "windows-x64", "macos-arm64") for v in ("3.11", "3.13")}
# `pip install --dry-run --report` for linux-x64 / Python 3.11 (download URLs only; the rest cut)
PIP_REPORT = {"install": [{"download_info": {"url": "https://files.pythonhosted.org/packages/" + path}} for path in (
    "bd/37/89f19c8c05505d0601ed5650156e50eb881ae3918786c8fd7262b4ee66d3/scipy-1.15.3-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl",
    "ef/0e/97dbca66347b8cf0ea8b529e6bb9367e337ba2e8be0ef5c1a545232abfde/scikit_learn-1.7.2-cp311-cp311-manylinux2014_x86_64.manylinux_2_17_x86_64.whl",
    "7a/80/26c4ad9459498fc9213dea7254c8d6cb7717b279306b070588a2781559d4/opencv_contrib_python_headless-4.11.0.86-cp37-abi3-manylinux_2_17_x86_64.manylinux2014_x86_64.whl",
    "b3/dd/2238b898e51bd6d389b7389ffb20d7f4c10066d80351187ec8e303a5a475/numpy-2.2.6-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl",
    "18/53/84099323c2ec4be98d935f63c033ac4151ee83836ca1050ede3b3aadf155/joblib-1.6.0-py3-none-any.whl",
    "a4/42/3b121b42b114919ffc6195a81c1c7065a465f62f46477fbdb87a07699e51/cloudpickle-3.1.3-py3-none-any.whl",
    "54/1b/831f2de4840a25db1dd7b1afea433ccafe6bb10aca07e13264f2079462d0/threadpoolctl-3.8.0-py3-none-any.whl",
)]}


@pytest.fixture(scope="module")
def manifest_text():
    return rw.MANIFEST.read_text()


def test_wheel_file_names_map_to_blender_platforms_and_pythons():
    assert rw.wheel_targets("scipy-1.15.3-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl") == {
        ("linux-x64", "3.11")}
    assert rw.wheel_targets("scikit_learn-1.7.2-cp313-cp313-win_amd64.whl") == {("windows-x64", "3.13")}
    assert rw.wheel_targets("opencv_contrib_python_headless-4.11.0.86-cp37-abi3-macosx_13_0_arm64.whl") == {
        ("macos-arm64", "3.11"), ("macos-arm64", "3.13")}
    assert rw.wheel_targets("cloudpickle-3.1.3-py3-none-any.whl") == TARGETS
    assert rw.wheel_targets("scipy-1.15.3-cp312-cp312-win_amd64.whl") == set()     # no Blender runs 3.12
    with pytest.raises(ValueError):
        rw.wheel_targets("scipy-1.15.3.tar.gz")


def test_pins_are_the_runtime_lines_of_the_requirements_files():
    assert rw.runtime_requirements("3.11") == [
        "numpy<2", "scipy==1.15.3", "scikit-learn==1.7.2", "opencv-contrib-python-headless==4.11.0.86"]
    assert rw.runtime_requirements("3.13")[0] == "numpy>=2"             # bpy is for the test venvs only


def test_report_wheels_drop_numpy_which_blender_ships():
    wheels = rw.report_wheels(PIP_REPORT)
    assert len(wheels) == 6 and wheels == sorted(wheels)
    assert not [w for w in wheels if w.startswith("numpy")]
    assert "cloudpickle-3.1.3-py3-none-any.whl" in wheels


def test_manifest_serves_every_package_on_every_target(manifest_text):
    listed = rw.manifest_wheels(manifest_text)
    assert listed == sorted(listed) and len(listed) == len(set(listed))
    needed = {"scipy", "scikit-learn", "opencv-contrib-python-headless", "joblib", "threadpoolctl", "cloudpickle"}
    for target in TARGETS:
        served = {rw.normalise(rw.WHEEL_NAME.match(w)["name"]) for w in listed if target in rw.wheel_targets(w)}
        assert served == needed, target                                   # and never numpy


def test_diff_reports_a_removed_and_a_stale_wheel(manifest_text):
    resolved = rw.manifest_wheels(manifest_text)
    assert rw.diff(resolved, resolved) == []
    without = [w for w in resolved if not w.startswith("cloudpickle")]
    assert rw.diff(without, resolved) == ["missing from manifest: cloudpickle-3.1.3-py3-none-any.whl"]
    stale = resolved + ["scipy-1.14.1-cp311-cp311-win_amd64.whl"]
    assert rw.diff(stale, resolved) == ["in manifest but not resolved: scipy-1.14.1-cp311-cp311-win_amd64.whl"]


def test_unpinned_dependencies_are_held_at_the_manifest_versions(manifest_text):
    assert rw.held_versions(rw.manifest_wheels(manifest_text)) == [
        "cloudpickle==3.1.3", "joblib==1.6.0", "threadpoolctl==3.8.0"]


def test_writing_the_list_keeps_the_rest_of_the_manifest(manifest_text):
    wheels = rw.report_wheels(PIP_REPORT)
    text = rw.with_wheels(manifest_text, wheels)
    assert rw.manifest_wheels(text) == wheels
    assert tomllib.loads(text)["wheels"] == [f"./wheels/{w}" for w in wheels]
    before, after = manifest_text.split("wheels = [")[0], text.split("wheels = [")[0]
    assert before == after and "scripts/resolve_wheels.py --write" in before
    assert rw.with_wheels(text, rw.manifest_wheels(manifest_text)) == manifest_text
