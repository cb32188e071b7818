"""Default accessories generated for a face mesh: full beard, moustache, topknot with band."""

from .catalogue import DEFAULT_ACCESSORIES, DefaultAccessory, make_beard, make_moustache, make_topknot
from .landmarks import FaceLandmarks, find_landmarks

__all__ = ["DEFAULT_ACCESSORIES", "DefaultAccessory", "make_beard", "make_moustache", "make_topknot",
           "FaceLandmarks", "find_landmarks"]
