# us_perception: scan conversion, coupling gate, segmentation, features, plausibility gate.
# Every parameter: us_perception/us_perception/params.py. Geometry = the simulator's C10UR-like
# probe; for a real probe set its radius, field of view, depth and beam/sample counts, and
# re-calibrate coupling_reference_gray on a well-coupled frame (us_perception/README.md).
us_perception:
  ros__parameters:
    layout: polar                 # polar (rows = samples, cols = beams) | sector
    probe_radius_m: 0.05
    probe_fov_deg: 70.0
    probe_depth_m: 0.18
    beams: 128
    samples: 512
    sector_width_px: 256
    sector_height_px: 192
    segmenter: onnx               # onnx | torch | classical
    model_path: ''                # '' = us_perception/models/unet_bladder.onnx (.pt for torch)
    threads: 1
    coupling_window_start_m: 0.012
    coupling_window_end_m: 0.09
    coupling_percentile: 90.0
    coupling_reference_gray: 153.0
    dynamic_range_db: 60.0
    coupling_min_quality: 0.5
    min_area: 0.002
    max_area: 0.35
    min_largest_fraction: 0.8
    max_edge_fraction: 0.05
    edge_band_px: 2
    publish_images: true
