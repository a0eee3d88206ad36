"""The payload estimator's module path of the 0.3 layout before the one estimator: a shim.

``sim/view/sagittal_plots.py`` still imports :class:`PayloadRLSConfig` from here (a file this
change could not edit); once it imports ``twmm_wbc.control.payload_config``, this module goes
and its path joins :data:`twmm_wbc.old_paths.MOVED` (-> ``twmm_wbc.control.estimation``).
``PayloadRLS`` warns and is :class:`twmm_wbc.deprecated.PayloadRLS`, the one estimator."""

from __future__ import annotations

from .estimation import __getattr__, payload_axis, payload_regressor  # noqa: F401 (PayloadRLS)
from .payload_config import PayloadRLSConfig

__all__ = ["PayloadRLSConfig", "payload_axis", "payload_regressor"]
