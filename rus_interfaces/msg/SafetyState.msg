# State of the independent safety supervisor (safety/state, reliable + transient local).
# Published on every change of level or reason, and at state_rate_hz.

uint8 OK = 0        # commands pass through (clamped to the velocity caps)
uint8 WARN = 1      # |F| >= warn_force_n: rising (+z, into tissue) motion is blocked
uint8 RETREAT = 2   # -z retreat: |F| >= retreat_force_n (until |F| < warn_force_n), command loss,
                    # stale or non-finite wrench, non-finite or out-of-range command
uint8 FAULT = 3     # no motion: waiting for inputs, or retreat travel limit reached

std_msgs/Header header       # stamp: supervisor clock at evaluation; frame_id: probe frame
uint8 level
string reason                # '' when OK, else one of: waiting_for_wrench, force_warn,
                             # force_retreat, wrench_stale, wrench_nonfinite, dimc_stale,
                             # dimc_nonfinite, dimc_out_of_range, force_cmd_stale,
                             # force_cmd_nonfinite, force_cmd_out_of_range, retreat_travel_limit
float64 force_norm_n         # last valid |F| [N] in the probe frame; NaN when no valid wrench yet
float64 warn_force_n         # effective thresholds [N], read-only parameters
float64 retreat_force_n
bool wrench_fresh
bool dimc_fresh
bool admittance_fresh
uint32 retreat_count         # number of entries into RETREAT since start-up
uint32 dropped_messages      # input messages dropped (wrong frame, malformed)
