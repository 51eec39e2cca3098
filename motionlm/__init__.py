"""motionlm: pose language models learned from human motion, and a multi-contact pose planner.

Stages (imports point upstream only): motion -> segmentation -> corpus -> lm -> planning; viz
may read any record. See README.md and docs/.
"""

__version__ = "0.1.0"
