# FR5 controller status as seen by fr5_bridge (fr5/status).

std_msgs/Header header
bool connected               # XML-RPC and state link both up
bool enabled                 # robot enabled
uint8 mode                   # 0 automatic, 1 manual (controller's robot_mode)
int32 main_code              # controller main fault code (0: none)
int32 sub_code               # controller sub fault code
bool estop                   # emergency stop pressed
float64 link_age_s           # age of the newest valid state packet [s]
bool servo_active            # bridge is streaming ServoCart increments
uint64 bad_frames            # state frames dropped (checksum, length, header)
