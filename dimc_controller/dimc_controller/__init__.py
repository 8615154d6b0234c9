"""Demonstration-Informed Image-Motion Controller (paper Sec. III-E): Find and Hold, the robot
self-probe, and the task-relevant view."""
