"""Figures inside "How it works" and the Preferences paragraph: the analysis stages' costs (bench/speed.py,
bench/occlusion.py), each pinned to one core by run_all."""

from __future__ import annotations

from .format import num, value


def _ms(results: dict, bench: str, key: str) -> str:
    return f"{num(value(results, bench, key))} ms"


def facemesh_pass(r: dict) -> str:
    return f"{_ms(r, 'speed', 'facemesh_ms')} a FaceMesh pass"


def two_crops(r: dict) -> str:
    two, one = value(r, "speed", "calibrated_ms"), value(r, "speed", "calibrated_one_crop_ms")
    return f"a calibrated frame takes {num(two)} ms with two crops, {num(one)} ms with one"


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
    "network_cost": network_cost,
    "network_saving": network_saving,
    "visibility_cost": visibility_cost,
}
