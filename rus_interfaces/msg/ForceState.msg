# State of the beam-axis admittance loop (force/state).

std_msgs/Header header       # stamp: stamp of the wrench that produced it; frame_id: probe frame
float64 force_target_n       # F* [N]
float64 force_norm_n         # |F| [N]
float64 error_n              # F* - |F| [N]; positive means press further (+z)
bool in_band                 # |error_n| <= dead_band_n
bool enabled                 # false: the loop commands v_z = 0
float64 cmd_vz_m_s           # commanded beam-axis velocity [m/s], +z into tissue
