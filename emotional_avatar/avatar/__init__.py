"""Avatar models as arrays: the default MakeHuman head, eyeballs, face units (ARKit shapes)."""

from .default import DefaultAvatar, build_default_avatar, load_default_avatar

__all__ = ["DefaultAvatar", "build_default_avatar", "load_default_avatar"]
