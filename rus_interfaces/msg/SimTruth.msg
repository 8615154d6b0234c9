# Simulator ground truth (sim/truth), for scoring only: no controller may subscribe to it.

std_msgs/Header header       # stamp: node clock when the world state was read; frame_id: world
uint64 sim_time_ns           # world time since the scenario started [ns]
float64 contact_force_n      # |contact force| on the probe face, noise-free [N]
float64 contact_fz_world_n   # its vertical (world z) component [N]
float64 surface_z_m          # contact surface height, world frame [m]
float64 surface_lift_m       # surface lift commanded by the syringe volume [m]
float64 indentation_m        # probe travel past the unloaded surface [m]
float64 syringe_volume_ml    # volume in the syringe line (tube or lumen) [mL]
float64 tcp_x_m              # probe TCP position, world frame [m]
float64 tcp_y_m
float64 tcp_z_m
float64 real_time_factor     # world time / wall time over the last second
