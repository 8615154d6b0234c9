"""Sonologger: the probe-clamped IMU board and ultrasound frames on one host clock."""
