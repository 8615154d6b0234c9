"""Synthetic B-mode ultrasound: a pure, ROS-free core (no rclpy, no OpenCV).

``ConvexProbe`` is the array geometry, ``UsScene`` what the world tells the synthesizer for one
frame, and ``BModeSynthesizer.render`` turns a scene into a polar frame (beams x samples) with its
exact ground-truth lumen mask.
"""

from sim_phantom.ultrasound.probe import ConvexProbe
from sim_phantom.ultrasound.scene import UsScene
from sim_phantom.ultrasound.synth import BModeSynthesizer, SynthParams, UsFrame

__all__ = ['BModeSynthesizer', 'ConvexProbe', 'SynthParams', 'UsFrame', 'UsScene']
