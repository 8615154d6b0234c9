"""Parameter schema of the perception node (config/us_perception.yaml). All read-only: geometry,
model and gates are fixed for a session, as they were for the paper's blind test."""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.schema import ParameterValueError, param, validate
from us_perception.coupling import CouplingParams
from us_perception.features import GateParams
from us_perception.geometry import SectorGeometry
from us_perception.pipeline import LAYOUTS, PipelineConfig
from us_perception.segmenters import REGISTRY

_G, _C, _P = SectorGeometry(), CouplingParams(), GateParams()


@dataclass(frozen=True)
class PerceptionParams:
    layout: str = param('polar', "What us/image_raw carries: 'polar' (rows = samples, columns = "
                        "beams) or 'sector' (the scanner's own scan conversion)", read_only=True,
                        choices=LAYOUTS)
    probe_radius_m: float = param(_G.radius_m, 'Convex array radius', unit='m', minimum=0.001,
                                  maximum=1.0, read_only=True)
    probe_fov_deg: float = param(_G.fov_deg, 'Sector opening angle', unit='deg', minimum=1.0,
                                 maximum=179.0, read_only=True)
    probe_depth_m: float = param(_G.depth_m, 'Imaging depth', unit='m', minimum=0.01,
                                 maximum=0.5, read_only=True)
    beams: int = param(_G.beams, 'Beams per frame (polar columns)', minimum=2, maximum=4096,
                       read_only=True)
    samples: int = param(_G.samples, 'Samples per beam (polar rows)', minimum=2, maximum=16384,
                         read_only=True)
    sector_width_px: int = param(_G.width_px, 'Sector image width (the model input width)',
                                 minimum=16, maximum=4096, read_only=True)
    sector_height_px: int = param(_G.height_px, 'Sector image height (the model input height)',
                                  minimum=16, maximum=4096, read_only=True)
    segmenter: str = param('onnx', f"Segmentation backend: {', '.join(sorted(REGISTRY))}",
                           read_only=True, choices=REGISTRY)
    model_path: str = param('', 'Model file of the onnx/torch backend; empty = the committed '
                            'us_perception/models/unet_bladder.{onnx,pt}', read_only=True)
    threads: int = param(1, 'CPU threads of the segmentation backend', minimum=1, maximum=64,
                         read_only=True)
    coupling_window_start_m: float = param(_C.window_start_m, 'Coupling gate: window start '
                                           'along the beam', unit='m', minimum=0.0,
                                           maximum=0.5, read_only=True)
    coupling_window_end_m: float = param(_C.window_end_m, 'Coupling gate: window end along the '
                                         'beam', unit='m', minimum=0.001, maximum=0.5,
                                         read_only=True)
    coupling_percentile: float = param(_C.percentile, 'Coupling gate: per-beam gray percentile',
                                       minimum=1.0, maximum=99.0, read_only=True)
    coupling_reference_gray: float = param(_C.reference_gray, 'Coupling gate: that percentile '
                                           'on a fully coupled beam (calibrated per probe and '
                                           'preset)', minimum=1.0, maximum=255.0, read_only=True)
    dynamic_range_db: float = param(_C.dynamic_range_db, 'Scanner log-compression range',
                                    unit='dB', minimum=1.0, maximum=200.0, read_only=True)
    coupling_min_quality: float = param(_C.min_quality, 'Coupling gate: frames below this '
                                        'quality are rejected', minimum=0.0, maximum=1.0,
                                        read_only=True)
    min_area: float = param(_P.min_area, 'Plausibility: smallest lumen area (fraction of the '
                            'sector)', minimum=0.0, maximum=1.0, read_only=True)
    max_area: float = param(_P.max_area, 'Plausibility: largest lumen area (fraction of the '
                            'sector)', minimum=0.0, maximum=1.0, read_only=True)
    min_largest_fraction: float = param(_P.min_largest_fraction, 'Plausibility: the largest '
                                        'component holds at least this fraction of the mask',
                                        minimum=0.0, maximum=1.0, read_only=True)
    max_edge_fraction: float = param(_P.max_edge_fraction, 'Plausibility: at most this fraction '
                                     'of the mask on the sector border band', minimum=0.0,
                                     maximum=1.0, read_only=True)
    edge_band_px: int = param(_P.edge_band_px, 'Width of the sector border band', unit='px',
                              minimum=1, maximum=64, read_only=True)
    publish_images: bool = param(True, 'Publish us/image_sector and us/mask (features are always '
                                 'published)', read_only=True)
    probe_frame: str = param('probe', 'frame_id of the published images and features',
                             read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        for name, value in (('sector_width_px', self.sector_width_px),
                            ('sector_height_px', self.sector_height_px)):
            if value % 32 and self.segmenter != 'classical':
                raise ParameterValueError(name, f'must be divisible by 32 for the U-Net (2x '
                                          f'pooling in, four poolings), got {value}')
        try:
            self.pipeline_config()
        except ValueError as exc:
            name = _field_of(str(exc))
            raise ParameterValueError(name, str(exc)) from exc

    def pipeline_config(self) -> PipelineConfig:
        g = SectorGeometry(radius_m=self.probe_radius_m, fov_deg=self.probe_fov_deg,
                           depth_m=self.probe_depth_m, beams=self.beams, samples=self.samples,
                           width_px=self.sector_width_px, height_px=self.sector_height_px)
        c = CouplingParams(window_start_m=self.coupling_window_start_m,
                           window_end_m=self.coupling_window_end_m,
                           percentile=self.coupling_percentile,
                           reference_gray=self.coupling_reference_gray,
                           dynamic_range_db=self.dynamic_range_db,
                           min_quality=self.coupling_min_quality)
        p = GateParams(min_area=self.min_area, max_area=self.max_area,
                       min_largest_fraction=self.min_largest_fraction,
                       max_edge_fraction=self.max_edge_fraction, edge_band_px=self.edge_band_px)
        return PipelineConfig(geometry=g, coupling=c, gate=p, layout=self.layout)


# Core dataclass field -> node parameter, to name the parameter when a core check fails.
_CORE_NAMES = {
    'SectorGeometry.height_px': 'sector_height_px', 'SectorGeometry.width_px': 'sector_width_px',
    'SectorGeometry.fov_deg': 'probe_fov_deg', 'SectorGeometry.radius_m': 'probe_radius_m',
    'SectorGeometry.depth_m': 'probe_depth_m',
    'CouplingParams.window_start_m': 'coupling_window_start_m',
    'CouplingParams.window_end_m': 'coupling_window_end_m',
    'GateParams.min_area': 'min_area', 'GateParams.max_area': 'max_area',
}


def _field_of(message: str) -> str:
    for key, name in _CORE_NAMES.items():
        if message.startswith(key):
            return name
    return message.split(':')[0]
