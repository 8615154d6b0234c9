"""Independent safety supervisor: the only source of ``safety/cmd_twist`` (paper Sec. III-F)."""
