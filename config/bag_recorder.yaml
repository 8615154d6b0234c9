# MCAP recorder (rus_bag): topics -> bags/<name>/ (metadata.yaml + <name>_0.mcap), raw CDR.
# Set the output per session: -p output:=bags/session_001 (empty: bags/rus_<YYYYmmdd_HHMMSS>).
bag_recorder:
  ros__parameters:
    output: ''
    # Sonologger session preset: the probe's IMU and frames and what perception makes of them.
    # Empty string = every topic on the graph (polled every discovery_period_s).
    topics: sonologger/imu,us/image_raw,us/features,us/mask
    exclude: /rosout,/parameter_events
    chunk_duration_s: 0.5            # a crash (even SIGKILL) loses at most this much
    chunk_size_mb: 4.0
    compression: zstd                # zstd, lz4 or none
    fsync: true                      # each chunk reaches the disk, not only the page cache
    discovery_period_s: 1.0
    report_period_s: 10.0
    queue_depth: 100
