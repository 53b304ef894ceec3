"""The optimiser: CasADi kinematics of the loaded model, section problems, pace planner."""
