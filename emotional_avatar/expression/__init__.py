"""Expression recognition from FaceMesh landmarks.

- ``features.py``    named FACS-inspired distance features relative to the user's neutral.
- ``units.py``       the features pooled into one measure per action unit (left/right averaged).
- ``prototypes.py``  FACS/EMFACS prototype rules from one neutral frame (the geometry-only option; the
                     default before calibration is the expression network, ``appearance.NetworkClassifier``).
- ``calibration.py`` per-user SVC (libsvm) on the user's own frames, reported by a held-out test across takes.
- ``neutral_adaptation.py`` a slow running estimate of the user's neutral (a calibration in another session).
- ``libsvm_proba.py`` libsvm's probability estimates of the fitted SVC, recomputed in numpy (per frame).
- ``persist.py``     calibration as validated JSON (no pickle): stored features, retrained on load.
- ``temporal.py``    HMM-style filter with hysteresis so the label does not flicker.
- ``analyzer.py``    the per-frame pipeline: tracking -> head pose -> features -> probabilities -> label
                     (photos: each on its own, ``stills``).
- ``collect.py``     landmarks of a whole source, for calibration.
- ``sheet.py``       contact sheets of annotated frames.
"""

CLASSES = ("neutral", "happy", "angry", "surprised", "sad")
