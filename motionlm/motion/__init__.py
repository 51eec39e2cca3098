"""Motion records and readers. ``read_motion(path, **options)`` picks the reader by content."""

from motionlm.motion.record import LIMBS, REQUIRED_POINTS, Motion, Skeleton, Surface, floor

__all__ = ["LIMBS", "REQUIRED_POINTS", "Motion", "Skeleton", "Surface", "floor", "read_motion"]


def read_motion(path, **options):
    """Read a motion file of any supported format (MMM legacy/2.0, TRC, BVH, DeepMimic JSON).

    The reader is chosen by the file's content, not its name. Raises MotionFormatError.
    """
    from motionlm.motion.readers import read_motion as _read

    return _read(path, **options)
