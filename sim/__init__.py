"""Simulation and the command-line app: PyBullet execution, rendering, and ``navexplain``.

PyBullet is imported only by the modules that simulate or render, never at package import.
"""
