# A syringe event for the simulated phantom (sim/syringe_cmd): deliver volume_ml into the line
# (negative: withdraw) at a constant rate over duration_s, starting when it arrives.

std_msgs/Header header
float64 volume_ml
float64 duration_s
