"""Runs: the one runner and its drivers, the sensors, logs and metrics, the paper's experiments
and the studies built on them."""
