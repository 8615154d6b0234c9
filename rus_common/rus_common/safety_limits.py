"""Hard speed limits of the probe motion: the one place the supervisor and the bridge read them.

Pure constants (no ROS). These are ceilings that no configuration may exceed: a node's
parameters may be stricter, never laxer. The safety supervisor caps its output
(``safety/cmd_twist``) at them; the FR5 bridge refuses a per-step cap that would let a servo
period's increment exceed them, so even a misconfigured supervisor cannot make the bridge move
the probe faster.

Why these values (neither is from the paper, which gives only the force envelope; both are
this project's envelope, architecture section 4: "thresholds are parameters with a hard upper
cap that configuration cannot exceed"):

- ``HARD_MAX_LINEAR_SPEED_M_S`` = 0.02 m/s (20 mm/s), per axis, probe frame: twice the
  supervisor's default cap (10 mm/s), which already covers every motion the loops command (the
  admittance approach, the 5 mm/s forced retreat). The factor is room to tune, not licence for
  fast motion on a patient. At the 8 ms servo period it is 0.16 mm per ServoCart increment.
- ``HARD_MAX_ANGULAR_SPEED_RAD_S`` = 15 deg/s, per axis: three times the supervisor's default
  (5 deg/s; DIMC corrections are a few degrees). The probe rotates about its face, 185 mm from
  the flange, so 15 deg/s already sweeps the flange at about 48 mm/s. At 8 ms: 0.12 deg per step.

The two packages once kept their own copies: the bridge said 15 deg/s, the supervisor 0.2618
rad/s (15.0002 deg/s, a rounding a hair laxer). The stricter exact value is kept here.
"""

from __future__ import annotations

import math

HARD_MAX_LINEAR_SPEED_M_S: float = 0.02
"""Ceiling on any linear velocity component of the probe [m/s] (20 mm/s)."""

HARD_MAX_ANGULAR_SPEED_DEG_S: float = 15.0
"""Ceiling on any angular velocity component of the probe [deg/s]."""

HARD_MAX_LINEAR_SPEED_MM_S: float = HARD_MAX_LINEAR_SPEED_M_S * 1000.0
"""The linear ceiling in the controller's unit [mm/s] (the FR5 bridge's increments)."""

HARD_MAX_ANGULAR_SPEED_RAD_S: float = math.radians(HARD_MAX_ANGULAR_SPEED_DEG_S)
"""The angular ceiling in SI [rad/s] (0.261799..., the supervisor's unit)."""
