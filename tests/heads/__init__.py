"""Heads the project never saw, made by code from the default avatar (CC0), for Avatar Set-up tests.

- ``foreign.py``  the builders: remeshed, decimated and subdivided, reshaped, slit mouth with eyes and
  teeth, centimetres Y-up, face-only mask. Each returns a mesh object linked into a collection.
- ``measure.py``  Avatar Set-up through the operator on one of them, then every EA key at 1.0 measured with
  ``emotional_avatar.deform.quality`` (inverted triangles, mouth stretch, lips crossing, neck and skull motion).
- ``closeups.py`` small Workbench renders of the mouth at each key, into the suite's output folder.
"""
