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

from us_perception.features import Features


class StampedFeatures(NamedTuple):
    """us_perception's features of the frame stamped ``stamp_ns`` (0: no frame)."""

    stamp_ns: int
    features: Features


NO_FRAME = StampedFeatures(0, Features.unavailable('no_frame'))


class LazyPerception:
    """The perception pipeline, built on first use (one per worker process)."""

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

    def features(self, stamp_ns: int, polar: np.ndarray) -> StampedFeatures:
        return StampedFeatures(int(stamp_ns), self._pipeline().process(polar).features)
