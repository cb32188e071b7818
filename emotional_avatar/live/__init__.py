"""Live mode without Blender: a worker thread that captures, analyses and steps the avatar driver.

- ``session.py``  ``LiveSession``: capture + analysis + ``AvatarDriver`` on one worker; ``latest_result()``.
- ``paced.py``    ``PacedSource``: a video played in real time (optionally looped), standing in for a webcam.
- ``camera_preview.py``  the camera preview: a small RGB frame with the landmarks, as Blender-ready float pixels.
- ``wizard.py``   ``CalibrationWizard``: guided per-expression recording, then training on the worker.
"""
