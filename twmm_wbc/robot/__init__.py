"""The robot: its description (URDF, parameters, presets, mounted arms), its Pinocchio models
(:class:`~.robot.Robot`, and the planar model of its sagittal view), its state and loading by name.

The shipped data (the paper robot's URDF and the base presets) are in ``data/``."""
