"""System identification of eq. 12: `host-tool identify run` (excitation, log) and `fit` (least squares)."""
