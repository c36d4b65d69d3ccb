"""Importable example systems, each with its closed form; the test suite runs them all.

=================  =======================================================
``bouncing_ball``  ball with restitution; jump times and Zeno time in closed form
``priority``       HyEQ Example 1.8: behaviour in C ∩ D under each priority
``zeno``           geometric Zeno timer, jump times 2 - 2**(1 - k)
``sampled_data``   sampled-data loop with a timer, jumps at exactly k * T_s
``thermostat``     hysteresis thermostat, no chattering
=================  =======================================================
"""

from . import bouncing_ball, priority, sampled_data, thermostat, zeno

ALL = (bouncing_ball, priority, zeno, sampled_data, thermostat)
