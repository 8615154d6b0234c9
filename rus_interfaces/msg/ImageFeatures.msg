# Mask features of one ultrasound frame (us/features), consumed by DIMC.

std_msgs/Header header       # stamp: stamp of the source us/image_raw frame
float64 area                 # mask pixels / sector pixels [0, 1]
float64 dx                   # (centroid column - image centre column) / image width, +right
float64 largest_component_fraction  # largest connected component / mask pixels [0, 1]
float64 coupling_quality     # raw-image coupling quality [0, 1]
bool valid                   # passed the coupling and plausibility gates
string gate_reason           # "" when valid, else the first gate that rejected the frame
