"""The exceptions of drillvision.

Bad input (a wrong dtype, a 3-D array, a NaN or out-of-range parameter, an unknown method or
key) raises the built-in ``ValueError``; a missing file ``FileNotFoundError``. What the Rust
code finds wrong with good input raises a subclass of :class:`DrillVisionError`.
"""

from __future__ import annotations


class DrillVisionError(Exception):
    """Base class of the errors drillvision raises on valid input."""


class DetectionError(DrillVisionError):
    """No hole was found; ``reason`` names why (``no_hole``, ``empty_image``, ``saturated``,
    ``cut_by_border``, ``several_candidates``, ``fit``; ``rim_hidden`` with
    :class:`NoHoleError` when too little of the rim is visible), one subclass per reason."""

    reason: str

    def __init__(self, message: str, reason: str = "") -> None:
        super().__init__(message)
        self.reason = reason


class NoHoleError(DetectionError):
    """No region large and elliptic enough to be the hole."""


class EmptyImageError(DetectionError):
    """The image has no contrast (all black, blank or constant)."""


class SaturatedImageError(DetectionError):
    """(Almost) every pixel is at full scale."""


class HoleCutByBorderError(DetectionError):
    """The hole touches or crosses the border of the image or region."""


class SeveralHolesError(DetectionError):
    """More than one hole-like region where one was expected."""


class FitError(DetectionError):
    """An ellipse fit of the pipeline failed."""


class CalibrationError(DrillVisionError):
    """The board image does not calibrate (missing, extra, off-grid or misplaced holes, ...)."""


class CalibrationFileError(DrillVisionError):
    """A calibration file cannot be read, parsed or written."""


class UncertaintyError(DrillVisionError):
    """The Monte Carlo engine refused (a non-finite model value, too few trials, ...)."""


class RecordsError(DrillVisionError):
    """A records file is not a valid drillvision records file."""


__all__ = [
    "DrillVisionError",
    "DetectionError",
    "NoHoleError",
    "EmptyImageError",
    "SaturatedImageError",
    "HoleCutByBorderError",
    "SeveralHolesError",
    "FitError",
    "CalibrationError",
    "CalibrationFileError",
    "UncertaintyError",
    "RecordsError",
]
