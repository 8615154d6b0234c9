"""One frame through perception: scan conversion, coupling gate, segmentation, features, gates.

Pure (no ROS, no clock): the node and the lockstep runner both call
``PerceptionPipeline.process``. A frame that fails the coupling gate is not segmented (it carries
no information, and the time is better left to the next frame): its mask is empty and its
features say 'no_coupling'.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from us_perception.coupling import CouplingGate, CouplingParams
from us_perception.features import FeatureExtractor, Features, GateParams
from us_perception.geometry import GeometryError, ScanConverter, SectorGeometry
from us_perception.segmenters import Segmenter

LAYOUTS = ('polar', 'sector')


@dataclass(frozen=True)
class PipelineConfig:
    geometry: SectorGeometry = field(default_factory=SectorGeometry)
    coupling: CouplingParams = field(default_factory=CouplingParams)
    gate: GateParams = field(default_factory=GateParams)
    layout: str = 'polar'
    """What arrives on us/image_raw: 'polar' (samples x beams) or 'sector' (already converted by
    the scanner, H x W of ``geometry``)."""

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise ValueError(f'PipelineConfig.layout: must be one of {LAYOUTS}, got '
                             f'{self.layout!r}')


@dataclass(frozen=True)
class StageTimes:
    """Seconds spent per stage (perf_counter)."""

    convert_s: float
    coupling_s: float
    segment_s: float
    features_s: float

    @property
    def total_s(self) -> float:
        return self.convert_s + self.coupling_s + self.segment_s + self.features_s


@dataclass(frozen=True)
class Result:
    sector: np.ndarray       # (H, W) uint8
    mask: np.ndarray         # (H, W) uint8 0/1
    features: Features
    times: StageTimes


class PerceptionPipeline:
    def __init__(self, config: PipelineConfig, segmenter: Segmenter) -> None:
        self.config = config
        self.segmenter = segmenter
        g = config.geometry
        self.converter = ScanConverter(g)
        self.coupling = CouplingGate(config.coupling, g.depth_m, g.samples)
        self.extractor = FeatureExtractor(self.converter.sector, g.edge_band(
            config.gate.edge_band_px), config.gate)
        self._sector_u8 = self.converter.sector.astype(np.uint8)
        self._empty = np.zeros(self.converter.sector_shape, np.uint8)
        self._empty.flags.writeable = False

    @property
    def input_shape(self) -> tuple[int, int]:
        """(rows, cols) of an accepted us/image_raw frame."""
        if self.config.layout == 'polar':
            return self.converter.polar_shape
        return self.converter.sector_shape

    def process(self, image: np.ndarray) -> Result:
        """Features of one mono8 frame of ``input_shape``. Raises GeometryError for a frame of
        another size or type (the caller counts and drops it)."""
        if image.dtype != np.uint8 or image.shape != self.input_shape:
            raise GeometryError(
                f'frame must be uint8 {self.input_shape[0]}x{self.input_shape[1]} '
                f'({self.config.layout}), got {image.dtype} {"x".join(map(str, image.shape))}')
        t0 = time.perf_counter()
        if self.config.layout == 'polar':
            polar, sector = image, self.converter.convert(image)
        else:
            polar, sector = self.converter.to_polar(image), image
        t1 = time.perf_counter()
        q = self.coupling.quality(polar)
        coupled = self.coupling.passes(q)
        t2 = time.perf_counter()
        if coupled:
            mask = cv2.bitwise_and(self.segmenter.segment(sector), self._sector_u8)
        else:
            mask = self._empty
        t3 = time.perf_counter()
        feats = self.extractor.extract(mask, q, coupled)
        t4 = time.perf_counter()
        return Result(sector=sector, mask=mask, features=feats,
                      times=StageTimes(t1 - t0, t2 - t1, t3 - t2, t4 - t3))
