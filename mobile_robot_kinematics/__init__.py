"""Kinematic simulation and control of a land-based mobile robot, eta_dot = J(psi) zeta."""
