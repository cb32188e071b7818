"""Cheap status look-ups the panels show (file checks and stored JSON; nothing is computed here)."""

from __future__ import annotations

import json


def rig_summary(obj) -> str | None:
    """"100 handles, 114 fixed vertices" for a set-up avatar, else None."""
    text = obj.get("emotional_avatar_rig") if obj is not None else None
    if not text:
        return None
    try:
        rig = json.loads(text)
        return f"{len(rig['handle_vertices'])} handles, {len(rig['fixed_vertices'])} fixed vertices"
    except (ValueError, KeyError, TypeError):
        return "set-up data unreadable: run Avatar Set-up again"


def calibration_report(settings) -> dict | None:
    """The last calibration report stored by the wizard (dict), or None."""
    if not settings.calibration_report:
        return None
    try:
        return json.loads(settings.calibration_report)
    except ValueError:
        return None
