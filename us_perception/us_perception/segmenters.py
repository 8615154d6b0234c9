"""Lumen segmentation backends behind one interface, chosen by name from a registry.

    seg = make_segmenter('onnx', model_path=default_model_path('onnx'), threads=2,
                         shape=(192, 256))
    mask = seg.segment(sector_u8)          # (H, W) uint8 0/1

- ``onnx``: the committed U-Net on ONNX Runtime (the node's default);
- ``torch``: the same network's weights in eager torch (the training framework; a reference and
  the benchmark's comparison);
- ``classical``: threshold + morphology, no model (a baseline, and a fallback for users without a
  trained model for their probe).

A model file that is missing, unreadable, not a model, or made for another image size raises
:class:`ModelError` whose message starts with the file's path.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from rus_common.registry import Registry

MODEL_DIR = Path(__file__).resolve().parent / 'models'
MODEL_STEM = 'unet_bladder'


class ModelError(RuntimeError):
    """A model file cannot be used; the message names the file."""


class Segmenter(Protocol):
    name: str

    def segment(self, sector: np.ndarray) -> np.ndarray:
        """(H, W) uint8 0/1 lumen mask of an (H, W) uint8 sector image (outside-sector pixels
        are 0 in the input and may be anything in the output: the caller masks them)."""
        ...


def default_model_path(backend: str) -> Path:
    return MODEL_DIR / f'{MODEL_STEM}.{"onnx" if backend == "onnx" else "pt"}'


def _check_file(path: Path) -> None:
    if not path.is_file():
        raise ModelError(f'{path}: model file not found')


class OnnxSegmenter:
    name = 'onnx'

    def __init__(self, model_path: Path, threads: int, shape: tuple[int, int]) -> None:
        import onnxruntime as ort
        path = Path(model_path)
        _check_file(path)
        so = ort.SessionOptions()
        so.intra_op_num_threads = threads
        so.inter_op_num_threads = 1
        so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        so.log_severity_level = 3
        # Idle pool threads sleep instead of spinning: on a 2-core machine shared with the
        # simulator and the control nodes, spinning workers steal the cores they wait for.
        so.add_session_config_entry('session.intra_op.allow_spinning', '0')
        try:
            self._session = ort.InferenceSession(str(path), so, providers=['CPUExecutionProvider'])
        except Exception as exc:   # ORT raises its own Fail/InvalidProtobuf/... types
            raise ModelError(f'{path}: not a usable ONNX model ({exc})') from exc
        inputs = self._session.get_inputs()
        if len(inputs) != 1 or list(inputs[0].shape[-2:]) != list(shape):
            got = [list(i.shape) for i in inputs]
            raise ModelError(f'{path}: model input {got} does not match the sector image '
                             f'{shape[0]}x{shape[1]}')
        self._input = inputs[0].name
        self._x = np.empty((1, 1, *shape), np.float32)

    def segment(self, sector: np.ndarray) -> np.ndarray:
        np.multiply(sector, np.float32(1.0 / 255.0), out=self._x[0, 0])
        logits = self._session.run(None, {self._input: self._x})[0]
        return (logits[0, 0] > 0.0).view(np.uint8)


class TorchSegmenter:
    name = 'torch'

    def __init__(self, model_path: Path, threads: int, shape: tuple[int, int]) -> None:
        import torch

        from us_perception.unet import UNet
        path = Path(model_path)
        _check_file(path)
        try:
            ckpt = torch.load(path, map_location='cpu', weights_only=True)
            net = UNet(tuple(ckpt['channels']), int(ckpt.get('downsample', 1)))
            net.load_state_dict(ckpt['state_dict'])
            trained_shape = tuple(ckpt['shape'])
        except Exception as exc:   # pickle, zip and key errors all mean "not our checkpoint"
            raise ModelError(f'{path}: not a usable U-Net checkpoint ({exc})') from exc
        if trained_shape != tuple(shape):
            raise ModelError(f'{path}: trained for {trained_shape}, the sector image is {shape}')
        torch.set_num_threads(threads)
        self._torch = torch
        self._net = net.eval()

    def segment(self, sector: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.inference_mode():
            x = torch.from_numpy(sector).to(torch.float32).mul_(1.0 / 255.0)[None, None]
            logits = self._net(x)[0, 0].numpy()
        return (logits > 0.0).view(np.uint8)


@dataclass(frozen=True)
class ClassicalParams:
    blur_sigma_px: float = 2.5
    """Gaussian smoothing of the speckle before thresholding, px."""
    threshold_fraction: float = 0.45
    """A pixel is dark (lumen) below this fraction of the sector's median smoothed gray."""
    open_px: int = 5
    """Opening kernel (removes speckle-sized dark spots), px."""
    close_px: int = 7
    """Closing kernel (fills the lumen's inner speckle), px."""
    margin_px: int = 4
    """Pixels this close to the sector border are not classified (the outside is dark too)."""
    min_component_px: int = 40
    """Dark components smaller than this are dropped."""


class ClassicalSegmenter:
    """Anechoic region detection: smooth, threshold against the frame's own tissue level, open,
    close, drop small components and fill holes."""

    name = 'classical'

    def __init__(self, sector_mask: np.ndarray, params: ClassicalParams = ClassicalParams()) \
            -> None:
        self.params = params
        k = np.ones((2 * params.margin_px + 1,) * 2, np.uint8)
        self._inner = cv2.erode(sector_mask.astype(np.uint8), k,
                                borderType=cv2.BORDER_CONSTANT, borderValue=0)
        self._inner_bool = self._inner.astype(bool)
        self._open = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.open_px,) * 2)
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.close_px,) * 2)

    def segment(self, sector: np.ndarray) -> np.ndarray:
        p = self.params
        blur = cv2.GaussianBlur(sector, (0, 0), p.blur_sigma_px)
        level = float(np.median(blur[self._inner_bool]))
        dark = ((blur < p.threshold_fraction * level) & self._inner_bool).view(np.uint8)
        dark = cv2.morphologyEx(dark, cv2.MORPH_OPEN, self._open)
        dark = cv2.morphologyEx(dark, cv2.MORPH_CLOSE, self._close)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(dark, connectivity=8)
        keep = np.zeros(n, np.uint8)
        keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= p.min_component_px
        out = keep[labels]
        # Fill holes: the background reachable from the image border is the outside.
        inv = (1 - out).astype(np.uint8)
        ff = inv.copy()
        cv2.floodFill(ff, None, (0, 0), 0)
        return out | ff


SegmenterFactory = Callable[..., Segmenter]


def _onnx(*, model_path: Path, threads: int, shape: tuple[int, int], **_) -> Segmenter:
    return OnnxSegmenter(model_path, threads, shape)


def _torch(*, model_path: Path, threads: int, shape: tuple[int, int], **_) -> Segmenter:
    return TorchSegmenter(model_path, threads, shape)


def _classical(*, sector_mask: np.ndarray, **_) -> Segmenter:
    return ClassicalSegmenter(sector_mask)


REGISTRY: Registry[SegmenterFactory] = Registry('segmenter', 'us_perception.segmenters')
REGISTRY.register('onnx')(_onnx)
REGISTRY.register('torch')(_torch)
REGISTRY.register('classical')(_classical)


def make_segmenter(name: str, *, model_path: Path | str | None = None, threads: int = 1,
                   shape: tuple[int, int], sector_mask: np.ndarray) -> Segmenter:
    """The backend ``name`` for sector images of ``shape`` (H, W); ``model_path`` None or ''
    means the committed model of that backend."""
    factory = REGISTRY[name]
    path = Path(model_path) if model_path else default_model_path(name)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f'threads: must be an integer >= 1, got {threads!r}')
    return factory(model_path=path, threads=threads, shape=tuple(shape),
                          sector_mask=sector_mask)
