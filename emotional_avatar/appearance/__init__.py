"""Appearance-based expression: face-api.js's expression network (MIT) run with numpy on a face crop.

- ``expression_net.py``  the network's forward pass and its TF.js weight format.
- ``crop.py``     the upright face crop it reads, from the tracked landmarks.
- ``model.py``    the network on a tracked face (``AppearanceModel``) and the person-independent
                  classifier built on it (``NetworkClassifier``).
"""

from .crop import face_crop
from .model import AppearanceModel, AppearanceReading, NetworkClassifier, load_expression_net, pool_probabilities
from .expression_net import NET_LABELS, ExpressionNet

__all__ = ["AppearanceModel", "AppearanceReading", "ExpressionNet", "NET_LABELS", "NetworkClassifier", "face_crop",
           "load_expression_net", "pool_probabilities"]
