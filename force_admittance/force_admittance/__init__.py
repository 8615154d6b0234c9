"""Beam-axis admittance force regulation (paper Sec. III-F)."""
