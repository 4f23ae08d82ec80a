"""Moving a robot with its compiled kernels: inverse/forward kinematics, velocities, simulated motion."""
