"""Segmentation: per-limb contacts -> support-pose intervals -> shape poses (the catalogue)."""

from motionlm.segmentation.contacts import ContactConfig, ContactTracks, LimbContactConfig, detect_contacts
from motionlm.segmentation.shapes import (
    CatalogueFormatError,
    ShapePoseCatalogue,
    ShapeSample,
    sample_from_interval,
    samples_from_motion,
    shape_code,
)
from motionlm.segmentation.support import SupportInterval, frame_supports, segment_motion, segment_support

__all__ = [
    "CatalogueFormatError",
    "ContactConfig",
    "ContactTracks",
    "LimbContactConfig",
    "ShapePoseCatalogue",
    "ShapeSample",
    "SupportInterval",
    "detect_contacts",
    "sample_from_interval",
    "samples_from_motion",
    "frame_supports",
    "segment_motion",
    "segment_support",
    "shape_code",
]
