"""Frame sources behind one interface: mono8 conversion, folder order and looping, video files,
the OpenCV capture path, registry and layout checks."""

from __future__ import annotations

import itertools
from pathlib import Path

import cv2
import numpy as np
import pytest

from sonologger_driver.frame_sources import (
    FRAME_SOURCES,
    FrameSourceError,
    SourceConfig,
    make_source,
    to_mono8,
)


def _clock():
    ticks = itertools.count(1000, 100)
    return lambda: next(ticks)


def test_to_mono8_converts_every_supported_input() -> None:
    grey = np.arange(12, dtype=np.uint8).reshape(3, 4)
    assert to_mono8(grey) is not None and np.array_equal(to_mono8(grey), grey)
    bgr = np.zeros((3, 4, 3), np.uint8)
    bgr[..., 2] = 255                                      # pure red in OpenCV's BGR order
    assert to_mono8(bgr)[0, 0] == 76                       # 0.299 * 255
    assert to_mono8(np.dstack([bgr, np.full((3, 4), 9, np.uint8)]))[0, 0] == 76
    assert to_mono8(np.full((2, 2), 0xABCD, np.uint16))[0, 0] == 0xAB
    assert to_mono8(np.eye(2, dtype=bool))[0, 0] == 255
    assert to_mono8(grey[:, :, None]).shape == (3, 4)
    out = to_mono8(grey[:, ::2])
    assert out.flags.c_contiguous and out.dtype == np.uint8
    with pytest.raises(ValueError):
        to_mono8(np.zeros((2, 2), np.float32))
    with pytest.raises(ValueError):
        to_mono8(np.zeros((2, 2, 2), np.uint8))


def test_registry_and_layout_checks() -> None:
    # The driver's own sources; others come through the entry-point group (the simulator's
    # 'sim' source: sim_phantom/test/test_frame_source.py).
    assert {'opencv_device', 'video_file', 'image_folder'} <= set(FRAME_SOURCES)
    with pytest.raises(KeyError, match='known'):
        make_source('gige', SourceConfig())
    with pytest.raises(ValueError):
        make_source('image_folder', SourceConfig(layout='cartesian'))


def test_image_folder_sorted_grey_and_looping(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / 'b_002.png'), np.full((8, 6, 3), (0, 0, 255), np.uint8))
    cv2.imwrite(str(tmp_path / 'a_001.png'), np.full((8, 6), 10, np.uint8))
    cv2.imwrite(str(tmp_path / 'c_003.jpg'), np.full((8, 6), 200, np.uint8))
    (tmp_path / 'notes.txt').write_text('not an image')
    src = make_source('image_folder', SourceConfig(uri=str(tmp_path), loop=True,
                                                   layout='sector', now_ns=_clock()))
    src.open()
    frames = [src.read() for _ in range(4)]
    assert [f.image[0, 0] for f in frames[:3]] == [10, 76, pytest.approx(200, abs=3)]
    assert frames[3].image[0, 0] == 10                     # looped
    assert all(f.image.shape == (8, 6) and f.image.dtype == np.uint8 for f in frames)
    assert [f.t_ns for f in frames] == [1000, 1100, 1200, 1300]
    assert [f.index for f in frames] == [0, 1, 2, 3]
    once = make_source('image_folder', SourceConfig(uri=str(tmp_path), loop=False))
    once.open()
    assert [once.read() is None for _ in range(4)] == [False, False, False, True]


def test_image_folder_errors(tmp_path: Path) -> None:
    with pytest.raises(FrameSourceError, match='no such folder'):
        make_source('image_folder', SourceConfig(uri=str(tmp_path / 'nope'))).open()
    with pytest.raises(FrameSourceError, match='no PNG'):
        make_source('image_folder', SourceConfig(uri=str(tmp_path))).open()


@pytest.fixture
def video(tmp_path: Path) -> Path:
    path = tmp_path / 'clip.avi'
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 10, (32, 24), True)
    for i in range(5):
        w.write(np.full((24, 32, 3), 40 * i, np.uint8))
    w.release()
    return path


def test_video_file_frames_in_order_then_loop_or_end(video: Path) -> None:
    src = make_source('video_file', SourceConfig(uri=str(video), loop=True))
    assert not src.paced_by_device
    src.open()
    values = [int(src.read().image.mean()) for _ in range(7)]
    assert values[:5] == pytest.approx([0, 40, 80, 120, 160], abs=4)
    assert values[5] == pytest.approx(0, abs=4)
    src.close()
    once = make_source('video_file', SourceConfig(uri=str(video), loop=False))
    once.open()
    assert sum(once.read() is not None for _ in range(6)) == 5
    with pytest.raises(FrameSourceError, match='no such file'):
        make_source('video_file', SourceConfig(uri=str(video) + '.x')).open()


def test_opencv_device_reads_a_capture_and_reports_its_loss(video: Path) -> None:
    src = make_source('opencv_device', SourceConfig(uri=str(video)))
    assert src.paced_by_device
    src.open()
    frames = [src.read() for _ in range(5)]
    assert frames[-1].image.shape == (24, 32)
    with pytest.raises(FrameSourceError, match='no frame'):   # the "device" stops delivering
        src.read()
    with pytest.raises(FrameSourceError, match='cannot open'):
        make_source('opencv_device', SourceConfig(uri=str(video) + '.missing')).open()
