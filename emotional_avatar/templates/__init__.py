"""Emotional templates (Section 5.3 of the paper): face paint aligned to the avatar and mixed by emotion.

- ``template.py``   a template (RGBA image + landmark pixels), user templates (PNG + JSON) and their checks.
- ``canonical.py``  the canonical face the built-in templates are drawn on.
- ``builtin.py``    the built-in set, drawn by code: kumadori, tears, blush, eye rings.
- ``uv.py``         UV islands and the handles' UVs on the face island.
- ``align.py``      the thin-plate-spline warp of a template into an avatar's UV layout.
"""

from .align import AlignedTemplate, align_template
from .builtin import BUILTIN_DRAWINGS, DEFAULT_FOR_EMOTION, builtin_template
from .template import Template, load_user_template, save_template

__all__ = ["AlignedTemplate", "align_template", "BUILTIN_DRAWINGS", "DEFAULT_FOR_EMOTION", "builtin_template",
           "Template", "load_user_template", "save_template"]
