"""Statics of PTINTO.md section 8: loads (loads.py), the feet's ground forces as a QP
(forces.py), the actuator loads by virtual work (actuators.py), work and cost of
transport (work.py), a trajectory's statics all at once or part by part (stream.py).
Importing it loads no solver: OSQP is imported by the first state that needs it.
"""
