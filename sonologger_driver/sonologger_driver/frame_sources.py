"""Ultrasound frame sources behind one interface, chosen by name from a registry.

Every source returns :class:`Frame` (a mono8 ``rows x cols`` uint8 image and the host time it was
received, ns on the clock ``now_ns`` the source was given, the same clock the IMU samples are
mapped to). Colour input is converted to grey, 16-bit input keeps its high byte.

- ``opencv_device``: ``cv2.VideoCapture`` of a device index (``'0'``) or a path/URL (a capture
  card, a probe's video output). Paced by the device.
- ``video_file``: frames of a video file, paced by the node at ``frame_rate_hz``; ``loop``
  restarts it at the end.
- ``image_folder``: the sorted ``*.png`` / ``*.jpg`` / ``*.jpeg`` files of a folder, paced by the
  node; ``loop`` restarts at the first.
- ``sim``: registered by the simulator package (``sim_phantom.ultrasound.frame_source``) through
  the ``sonologger_driver.frame_sources`` entry-point group; the driver does not import it.

``layout`` says what the source gives: ``polar`` (rows = samples along the beam from the face,
columns = beams from the probe's -x side, as ``sim_phantom`` publishes) or ``sector`` (a
scan-converted image). The driver publishes it in its status; it does not convert.

:meth:`FrameSource.read` returns ``None`` when no frame is due (end of a non-looping file) and
raises :class:`FrameSourceError` when the source failed (device gone, unreadable file).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from rus_common.registry import Registry

LAYOUTS = ('polar', 'sector')
IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg')


class FrameSourceError(RuntimeError):
    """The source cannot deliver (device lost, file missing or unreadable)."""


class Frame(NamedTuple):
    """image: (rows, cols) uint8 mono8. t_ns: host receive time, ns. index: frame count of this
    source since it was opened."""

    image: np.ndarray
    t_ns: int
    index: int


def to_mono8(image: np.ndarray) -> np.ndarray:
    """A C-contiguous (rows, cols) uint8 image from grey, BGR, BGRA (OpenCV order), 16-bit or
    boolean input; ``ValueError`` for anything else."""
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim == 3 and a.shape[2] in (3, 4):
        import cv2

        if a.dtype != np.uint8:
            a = to_mono8_depth(a)
        a = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY if a.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f'to_mono8: expected a 2-D grey or 3-channel image, got {a.shape}')
    return np.ascontiguousarray(to_mono8_depth(a))


def to_mono8_depth(a: np.ndarray) -> np.ndarray:
    if a.dtype == np.uint8:
        return a
    if a.dtype == np.bool_:
        return a.astype(np.uint8) * 255
    if a.dtype == np.uint16:
        return (a >> 8).astype(np.uint8)
    raise ValueError(f'to_mono8: unsupported pixel type {a.dtype}')


@dataclass(frozen=True)
class SourceConfig:
    """uri: what to open (device index/path, file, folder, 'seed=N'). loop: restart files and
    folders at the end. layout: 'polar' | 'sector'. now_ns: the host clock (ns) frames are
    stamped on."""

    uri: str = ''
    loop: bool = True
    layout: str = 'polar'
    now_ns: Callable[[], int] = time.monotonic_ns


class FrameSource:
    """The interface: ``open()``, ``read() -> Frame | None``, ``close()``.

    ``paced_by_device``: ``read`` blocks until the device has a frame (the caller should not add
    its own pacing); otherwise frames are available at once and the caller paces them.
    """

    name = ''
    paced_by_device = False
    layouts: tuple[str, ...] = LAYOUTS

    def __init__(self, config: SourceConfig) -> None:
        if config.layout not in self.layouts:
            raise ValueError(f"frame source '{self.name}' gives {'/'.join(self.layouts)} "
                             f"frames, not '{config.layout}'")
        self.config = config
        self.layout = config.layout
        self.frames = 0

    def open(self) -> None:
        raise NotImplementedError

    def read(self) -> Frame | None:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def describe(self) -> str:
        return f'{self.name} {self.config.uri}'.strip()

    def _frame(self, image: np.ndarray) -> Frame:
        t_ns = self.config.now_ns()
        frame = Frame(to_mono8(image), t_ns, self.frames)
        self.frames += 1
        return frame


# Other packages add sources through the entry-point group 'sonologger_driver.frame_sources'
# (the simulator's 'sim' source is one), so the driver imports none of them.
FRAME_SOURCES: Registry[type[FrameSource]] = Registry('frame source',
                                                      'sonologger_driver.frame_sources')


def make_source(name: str, config: SourceConfig) -> FrameSource:
    """The source registered as ``name``; ``KeyError`` naming the known ones otherwise."""
    return FRAME_SOURCES[name](config)


class _Capture(FrameSource):
    """Shared by the OpenCV device and the video file."""

    def __init__(self, config: SourceConfig) -> None:
        super().__init__(config)
        self._cap = None

    def _target(self):
        return self.config.uri

    def open(self) -> None:
        import cv2

        self.close()
        cap = cv2.VideoCapture(self._target())
        if not cap.isOpened():
            cap.release()
            raise FrameSourceError(f'{self.name}: cannot open {self.config.uri!r}')
        self._cap = cap

    def close(self) -> None:
        cap, self._cap = self._cap, None
        if cap is not None:
            cap.release()

    def _grab(self) -> np.ndarray | None:
        if self._cap is None:
            raise FrameSourceError(f'{self.name}: not open')
        ok, image = self._cap.read()
        return image if ok and image is not None else None


@FRAME_SOURCES.register('opencv_device')
class OpenCvDeviceSource(_Capture):
    """``uri``: a device index ('0', '1') or anything ``cv2.VideoCapture`` opens. A failed grab
    is a lost device (:class:`FrameSourceError`); the node re-opens it with back-off."""

    paced_by_device = True

    def _target(self):
        uri = self.config.uri.strip()
        return int(uri) if uri.isdigit() else uri

    def read(self) -> Frame | None:
        image = self._grab()
        if image is None:
            raise FrameSourceError(f'{self.name}: no frame from {self.config.uri!r}')
        return self._frame(image)


@FRAME_SOURCES.register('video_file')
class VideoFileSource(_Capture):
    """``uri``: a video file. At the end: back to the first frame if ``loop``, else ``None``."""

    def open(self) -> None:
        if not os.path.isfile(self.config.uri):
            raise FrameSourceError(f'{self.name}: no such file {self.config.uri!r}')
        super().open()

    def read(self) -> Frame | None:
        image = self._grab()
        if image is None and self.config.loop:
            self.open()                     # re-open: seeking is unreliable across codecs
            image = self._grab()
        return None if image is None else self._frame(image)


@FRAME_SOURCES.register('image_folder')
class ImageFolderSource(FrameSource):
    """``uri``: a folder; its PNG/JPEG files in sorted name order."""

    def __init__(self, config: SourceConfig) -> None:
        super().__init__(config)
        self.files: list[Path] = []
        self._next = 0

    def open(self) -> None:
        folder = Path(self.config.uri)
        if not folder.is_dir():
            raise FrameSourceError(f'{self.name}: no such folder {self.config.uri!r}')
        self.files = sorted(p for p in folder.iterdir()
                            if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
        if not self.files:
            raise FrameSourceError(f'{self.name}: no PNG/JPEG files in {self.config.uri!r}')
        self._next = 0

    def read(self) -> Frame | None:
        import cv2

        if self._next >= len(self.files):
            if not self.config.loop:
                return None
            self._next = 0
        path = self.files[self._next]
        self._next += 1
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise FrameSourceError(f'{self.name}: cannot read {path}')
        return self._frame(image)
