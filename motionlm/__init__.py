"""motionlm: pose language models learned from human motion, and a multi-contact pose planner.

Stages (imports point upstream only): motion -> segmentation -> corpus -> viz -> prepare -> lm
-> planning -> study, with _io and errors usable by all; viz reads motion and segmentation records
and is handed plans and tables (the import-linter contracts in pyproject.toml). See README.md and
docs/.
"""

__version__ = "0.1.0"
