# State of the Demonstration-Informed Image-Motion Controller (dimc/state).

uint8 IDLE = 0
uint8 FIND = 1
uint8 HOLD = 2

std_msgs/Header header
uint8 mode
uint32 find_pass             # current Find pass (0 before the first)
float64 best_area            # best mask area seen in this acquisition
float64 cumulative_correction_deg  # cumulative in-plane (theta_y) correction in Hold [deg]
string reason                # why the controller is in this mode
