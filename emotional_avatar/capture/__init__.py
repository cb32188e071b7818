"""Frame sources: a webcam by index, a video file, a folder of images, and a thread that hands over the
latest frame of a live source.

- ``frame.py``    the Frame record every source yields (RGB uint8, time, index).
- ``source.py``   FrameSource, the base every source shares (read, release, iteration, ``with``).
- ``camera.py``   webcam by index, with the OpenCV backend chosen per platform and a fallback.
- ``video.py``    video file.
- ``images.py``   a single image or a folder of images.
- ``threaded.py`` a capture thread that keeps only the newest frame (no growing queue).
- ``open.py``     ``open_source(spec)``: pick the right source for a path or camera index.
"""

from .camera import CameraSource
from .frame import Frame
from .images import ImageFolderSource
from .open import open_source
from .source import FrameSource
from .threaded import LatestFrameCapture
from .video import VideoSource

__all__ = ["CameraSource", "Frame", "FrameSource", "ImageFolderSource", "LatestFrameCapture", "VideoSource",
           "open_source"]
