"""Figures (matplotlib) and viewers (meshcat) of a run."""
