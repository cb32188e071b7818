"""Emotional Avatar core: everything that does not need Blender.

Arrays in, arrays out. Nothing in this package imports ``bpy``; the Blender layer
(``operators/``, ``panels/`` at the extension's root) calls into it.

Folders, one concern each:

- ``mesh/``     polygon meshes as numpy arrays: OBJ and MakeHuman target I/O, triangulation.
- ``assets/``   files the extension needs at run time (landmark models, the default avatar):
                where they live, how set-up fetches and checks them, clear errors when missing.
- ``capture/``  frame sources: webcam (per-platform backend), video file, image folder, latest-frame thread.
- ``landmarks/`` BlazeFace + FaceMesh through cv2.dnn, tracking, One Euro smoothing, head pose,
                face visibility (a hand over the face).
- ``appearance/`` face-api.js's expression network on the face crop (TF.js weights, run by cv2.dnn).
- ``expression/`` named FACS-inspired features, FACS rules, per-user SVC calibration (JSON, no pickle),
                temporal filter, and the per-frame analyzer tying them together.
- ``files/``    the one writer of every output (temp beside the target, fsync, rename) and output-path checks.
- ``cli/``      ``python -m emotional_avatar <command>``: one module per command.
"""

__version__ = "0.1.0"
