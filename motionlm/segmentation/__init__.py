"""Segmentation: per-limb contacts -> support-pose intervals -> shape poses (the catalogue)."""
