"""Targets in time and plans: trajectories, waypoints, end-effector windows, reach plans."""
