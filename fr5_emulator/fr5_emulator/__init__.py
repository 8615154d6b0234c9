"""A simulated Fairino FR5 controller that speaks the real TCP protocol.

``kinematics`` (Pinocchio FK/IK from the DH table), ``arm`` (the backend protocol and an ideal
kinematic arm), ``state_packet`` (the 1236-byte 20004 frame), ``controller`` (the pure core of the
XML-RPC methods), ``server`` (the sockets: 20003, 20004, 8080) and ``main`` (the console script).
"""
