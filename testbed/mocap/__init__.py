"""Simulated motion capture: the overhead camera, its faults, the thesis packet and frames.

Everything here is pure (numpy, OpenCV maths): no sockets, no PyBullet. The mocap process
feeds true poses in and sends the packets this package builds.
"""
