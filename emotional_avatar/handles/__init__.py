"""Handle vertices: the ~100 points of the FaceMesh layout placed on an avatar's face.

- ``layout.py``     which FaceMesh landmarks are handles, grouped by face part.
- ``pinhole.py``    a pinhole camera model (pixels <-> rays), built from any renderer's camera.
- ``placement.py``  render-detect-raycast: 2D landmarks of a render -> handle vertex indices.
"""

from .pinhole import PinholeCamera
from .layout import HANDLE_LANDMARKS, HANDLE_PARTS
from .placement import HandlePlacement, place_handles

__all__ = ["PinholeCamera", "HANDLE_LANDMARKS", "HANDLE_PARTS", "HandlePlacement", "place_handles"]
