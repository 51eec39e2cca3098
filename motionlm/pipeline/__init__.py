"""The pipeline layer: the jobs of the Hydra apps as plain functions of a typed config.

- :mod:`motionlm.pipeline.schema`: every app's typed configuration (Hydra structured configs) and
  the project root.
- :mod:`motionlm.pipeline.jobs`: the sweep job, training, comparison and the plan's inputs; a
  model fitted on the whole corpus and saved for the planner (``model.from_run``); exit codes.
- :mod:`motionlm.pipeline.plan`: plan one task and write its run directory (the plan app and the
  reproduce job's plans alike).
- :mod:`motionlm.pipeline.reproduce`: the main job.

The thin ``experiments/*.py`` apps compose the config, call :func:`motionlm.pipeline.schema.typed_config`
and one function here.
- :mod:`motionlm.pipeline.prepare`: the prepare job (its stages are in :mod:`motionlm.prepare`).
"""
