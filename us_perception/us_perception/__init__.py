"""Ultrasound perception (paper Sec. III-D): ROS-free cores and one thin node.

``geometry`` maps polar frames to the sector image, ``coupling`` is the raw-image coupling gate,
``segmenters`` holds the segmentation backends behind one interface, ``features`` reduces a mask to
what DIMC reads and applies the plausibility gate, ``pipeline`` composes them, ``fstar`` is the F*
search core. ``node`` is the ROS wrapper.
"""
