"""Expression recognition from FaceMesh landmarks.

- ``features.py``    named FACS-inspired distance features relative to the user's neutral.
- ``prototypes.py``  person-independent classifier: FACS/EMFACS prototype rules from one neutral frame.
- ``calibration.py`` per-user SVC (libsvm) trained on the user's own frames; cross-validation report.
- ``persist.py``     calibration as validated JSON (no pickle): stored features, retrained on load.
- ``temporal.py``    HMM-style filter with hysteresis so the label does not flicker.
"""

CLASSES = ("neutral", "happy", "angry", "surprised", "sad")
