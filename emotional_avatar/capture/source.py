"""What every frame source shares: ``read()`` and ``release()``, iteration, and ``with`` that releases."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Iterator

from .frame import Frame


class FrameSource(ABC):
    """A source of Frames. ``read()`` gives the next one (None at the end); ``release()`` frees what the
    source holds (a device, a file) and is safe to call twice. Iterating reads until the end; leaving a
    ``with`` block releases."""

    @abstractmethod
    def read(self) -> Frame | None:
        """The next frame, or None when the source has ended."""

    @abstractmethod
    def release(self) -> None:
        """Free the source; later reads give no frame."""

    def __iter__(self) -> Iterator[Frame]:
        while (frame := self.read()) is not None:
            yield frame

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
