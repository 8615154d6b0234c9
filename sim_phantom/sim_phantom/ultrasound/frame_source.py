"""The ``sim`` frame source of ``sonologger_driver``: the B-mode synthesizer on a fixed scene.

Registered through the driver's ``sonologger_driver.frame_sources`` entry-point group (this
package's setup.py), so the driver runs a simulated probe without importing the simulator:
the probe pressing 3 N on a flat phantom with a lumen 6 cm deep, polar layout; ``uri`` may name
the seed (``'seed=3'``).
"""

from __future__ import annotations

import numpy as np

from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe, UsScene
from sonologger_driver.frame_sources import Frame, FrameSource, FrameSourceError, SourceConfig


class SimSource(FrameSource):
    """The B-mode synthesizer on a fixed scene; polar frames (rows = samples, cols = beams)."""

    layouts = ('polar',)
    SURFACE_Z_M = 0.0
    LUMEN_CENTRE_M = (0.0, 0.0, -0.06)
    LUMEN_RADII_M = (0.02, 0.02, 0.015)
    CONTACT_FORCE_N = 3.0

    def __init__(self, config: SourceConfig) -> None:
        super().__init__(config)
        uri = config.uri.strip()
        self.seed = 0
        if uri:
            key, _, value = uri.partition('=')
            if key != 'seed' or not value.isdigit():
                raise ValueError(f"frame source 'sim': uri must be '' or 'seed=N', got {uri!r}")
            self.seed = int(value)
        self._synth = None
        self._scene = None

    def open(self) -> None:
        pose = np.eye(4)
        pose[:3, :3] = np.diag([1.0, -1.0, -1.0])      # beam (probe z) pointing down into tissue
        pose[2, 3] = self.SURFACE_Z_M
        self._scene = UsScene(probe_T_world=pose, surface_z_m=self.SURFACE_Z_M,
                              lumen_centre_m=np.array(self.LUMEN_CENTRE_M),
                              lumen_radii_m=np.array(self.LUMEN_RADII_M),
                              contact_force_n=self.CONTACT_FORCE_N)
        self._synth = BModeSynthesizer(ConvexProbe(), seed=self.seed)

    def read(self) -> Frame | None:
        if self._synth is None:
            raise FrameSourceError('sim: not open')
        polar = self._synth.render(self._scene, self.frames).polar     # (beams, samples)
        return self._frame(polar.T)                                   # rows = samples
