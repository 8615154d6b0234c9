"""Image features of the frames the labels use, with the us_perception cores.

Segmenting every frame of a corpus (45,902 frames) would cost minutes; the statistics need only
the lateral offset before each move. For each accepted move the pipeline takes the latest frame
whose content time (stamp - tau) is at or before the move's onset and runs
:class:`us_perception.pipeline.PerceptionPipeline` on it; if that frame is gated (no target,
no coupling, ...) it tries up to ``fallback_frames`` earlier pre-move frames (the probe is still,
so they show the same view). The move's features are those of the first valid frame, or the
gated result of the latest frame when none is valid.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class FrameFeatures(NamedTuple):
    stamp_ns: int
    area: float
    dx: float
    largest_component_fraction: float
    coupling_quality: float
    valid: bool
    gate_reason: str


NO_FRAME = FrameFeatures(0, float('nan'), float('nan'), float('nan'), float('nan'), False,
                         'no_frame')


class FeatureExtractor:
    """Lazily built perception pipeline (one per worker process)."""

    def __init__(self, backend: str = 'onnx', model_path: str | None = None) -> None:
        self.backend = backend
        self.model_path = model_path
        self._pipe = None

    def _pipeline(self):
        if self._pipe is None:
            from us_perception.geometry import ScanConverter
            from us_perception.pipeline import PerceptionPipeline, PipelineConfig
            from us_perception.segmenters import make_segmenter
            conv = ScanConverter()
            seg = make_segmenter(self.backend, model_path=self.model_path, threads=1,
                                 shape=conv.sector_shape, sector_mask=conv.sector)
            self._pipe = PerceptionPipeline(PipelineConfig(), seg)
        return self._pipe

    def features(self, stamp_ns: int, polar: np.ndarray) -> FrameFeatures:
        f = self._pipeline().process(polar).features
        return FrameFeatures(int(stamp_ns), float(f.area), float(f.dx),
                             float(f.largest_component_fraction), float(f.coupling_quality),
                             bool(f.valid), str(f.gate_reason))
