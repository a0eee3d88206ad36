"""The plants: the plant protocol and its backends (the sagittal plant, the exact 3D plant,
MuJoCo), their dynamics, integrators, contacts, loads and pushes.

``twmm_wbc.sim.plant`` was the sagittal plant's module before 0.3.0: its names still resolve
here for one release, with a ``DeprecationWarning`` (:func:`twmm_wbc.old_paths.package_getattr`);
the sagittal plant is :mod:`.sagittal` now.
"""

from twmm_wbc.old_paths import package_getattr

__getattr__ = package_getattr(__name__)
