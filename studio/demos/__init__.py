"""Demonstrations: the recorded joint angles, hand path and object positions, and their files.

A :class:`~studio.demos.demonstration.Demonstration` is what the simulated world records and what the
learning reads; it is plain data and may import only :mod:`studio.learn` (and the studio's exceptions).
"""
