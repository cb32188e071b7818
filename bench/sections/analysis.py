"""Figures inside docs/architecture.md and the preferences of docs/workflow.md: the analysis stages' costs
(bench/speed.py, bench/occlusion.py), each pinned to one core by run_all."""

from __future__ import annotations

from .format import num, value


def _ms(results: dict, bench: str, key: str) -> str:
    return f"{num(value(results, bench, key))} ms"


def facemesh_pass(r: dict) -> str:
    return f"{_ms(r, 'speed', 'facemesh_ms')} a FaceMesh pass"


def two_crops(r: dict) -> str:
    two, one = value(r, "speed", "calibrated_ms"), value(r, "speed", "calibrated_one_crop_ms")
    return f"a frame calibrated on the geometry alone takes {num(two)} ms with two crops, {num(one)} ms with one"


def fast_network(r: dict) -> str:
    """The fast setting's cost and its person-independent accuracy on the posed and the crying video."""
    fast = value(r, "speed", "uncalibrated_fast_ms")
    return (f"{num(fast)} ms a frame uncalibrated with one crop (≈ {1000 / fast:.0f} fps; every frame: "
            f"{num(value(r, 'speed', 'uncalibrated_one_crop_ms'))} ms), and the network's raw labels on the posed "
            f"video / the crying one {value(r, 'recognition_videos', 'smile_neutral_fast_raw'):.3f} / "
            f"{value(r, 'recognition_videos', 'sad_to_happy_fast_raw'):.3f} balanced (every frame, two crops: "
            f"{value(r, 'recognition_videos', 'smile_neutral_network_raw'):.3f} / "
            f"{value(r, 'recognition_videos', 'sad_to_happy_network_raw'):.3f})")


def network_cost(r: dict) -> str:
    return _ms(r, "speed", "network_ms")


def network_saving(r: dict) -> str:
    with_network, without = value(r, "speed", "calibrated_with_network_ms"), value(r, "speed", "calibrated_ms")
    return f"{num(with_network - without)} ms"


def visibility_cost(r: dict) -> str:
    return _ms(r, "occlusion", "update_ms")


INLINE = {
    "facemesh_pass": facemesh_pass,
    "two_crops": two_crops,
    "fast_network": fast_network,
    "network_cost": network_cost,
    "network_saving": network_saving,
    "visibility_cost": visibility_cost,
}
