# Where things are (motionlm.pipeline.schema.Paths): root_dir is $PROJECT_ROOT, which the apps set
# to the repository (the folder of conf/) unless you set it; output_dir is Hydra's run directory;
# shared_dir is ../shared beside the repository. Every app reads and writes relative to root_dir,
# so it runs the same from any working directory.
defaults:
  - paths_schema
  - _self_
