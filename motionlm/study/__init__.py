"""Studies over the models: sweep jobs, comparison tables, the learning curve and the report.

- :mod:`motionlm.study.jobs`: one configuration = k-fold CV (``cross_validate`` + ``fit_scorer``)
  written to its run directory as ``metrics.json``; resumable; TensorBoard hparams.
- :mod:`motionlm.study.compare`: scan run directories into pandas; the paper's Table II layout as
  Markdown, CSV and LaTeX; the neural-vs-n-gram table.
- :mod:`motionlm.study.learning_curve`: perplexity against corpus size for several models.
- :mod:`motionlm.study.report`: the Markdown report of ``experiments/reproduce.py``.

The jobs of the apps themselves (the reproduce job included) are in :mod:`motionlm.pipeline`.
"""
