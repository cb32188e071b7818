"""From recognised expressions to handle displacements (Section 5 of the paper).

- ``recipes.py``        the four expressions as FACS/ARKit face-unit recipes with onset timing.
- ``displacements.py``  displacement sets D (handle motion from neutral to peak), their storage,
                        and the similarity transform D -> D' onto an avatar's handles.
- ``defaults.py``       the default sets that ship with the extension, authored on the default avatar.
- ``patterns.py``       handle patterns that become shape keys (expression peaks, user-detail patterns).
- ``driver.py``         the per-frame step: analysis -> smoothed weights -> shape-key values and live handles.
"""

EXPRESSIONS = ("happy", "angry", "surprised", "sad")
