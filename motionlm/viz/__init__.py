"""Figures (matplotlib, Agg backend): the layer between prepare and corpus.

viz reads the records of the stages below it (motion, segmentation) and draws what the stages
above it (prepare, lm, planning, study) hand it; it imports none of those upper stages, which
import it lazily, inside the functions that draw (the import-linter contract in pyproject.toml
checks this). A plan, a task or a Table II reach viz as duck-typed objects (the protocols in
:mod:`motionlm.viz.plan` and :mod:`motionlm.viz.tables`).

- :mod:`motionlm.viz.skeleton`: shape poses as stick figures (``draw_pose``, ``plot_catalogue``);
- :mod:`motionlm.viz.catalogue`: the shape-pose catalogue figure (``save_catalogue_figure``);
- :mod:`motionlm.viz.timeline`: one motion's contacts and support intervals (``plot_timeline``);
- :mod:`motionlm.viz.gait`: per-task gait figures against the literature (``plot_gait``);
- :mod:`motionlm.viz.plan`: the Fig. 5-style figure of a plan (``plan_figure``);
- :mod:`motionlm.viz.tables`: the Table II heat map, the learning curve, a plan's contact chart;
- :mod:`motionlm.viz.tensorboard`: a saved PNG logged into TensorBoard (``log_png``).

This package imports nothing itself: matplotlib loads when a figure module is imported.
"""
