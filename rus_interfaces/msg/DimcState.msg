# State of the Demonstration-Informed Image-Motion Controller (dimc/state), one per control tick.
# Coordinates are relative to the acquisition's start pose, in its probe frame, in the order
# theta_x, theta_y, theta_z [deg], x, y [mm] (dimc_controller/axes.py).

uint8 IDLE = 0               # waiting for contact, coupling and fresh inputs
uint8 FIND = 1               # sweeping the search axes one at a time
uint8 HOLD = 2               # centring the view on the centring axis
uint8 HOME = 3               # driving back to the start pose (rotation budget spent)
uint8 RETURN = 4             # driving back to the best pose, then Find

std_msgs/Header header
uint8 mode
uint32 find_pass             # current Find pass (0 before the first)
string axis                  # axis being swept (Find) or centred (Hold); '' otherwise
float64 search_range         # half range of the current sweep [deg or mm, as the axis]
float64 area                 # newest mask area seen [fraction of the sector]
float64 dx                   # newest lateral centroid offset [image widths]
float64 best_area            # best mask area seen in this acquisition
float64[5] best_coords       # coordinates where best_area was seen
float64[3] best_position_m   # TCP position where best_area was seen (robot base frame)
float64[4] best_orientation  # and its orientation, quaternion x, y, z, w
float64[5] coords            # current coordinates
float64 total_rotation_deg   # rotation away from the start pose [deg]
float64 cumulative_correction  # Hold correction since entering Hold [deg or mm, as the axis]
bool task_view               # the newest frame shows the task-relevant view (dimc_controller.view)
bool commanding              # the published twist is non-zero
string reason                # why the controller is in this mode (the last transition)
string hold_reason           # why the twist is zero now ('' when moving)
