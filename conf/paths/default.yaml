# Where runs write. Hydra's run directory is the output folder of every app.
root_dir: ${oc.env:PROJECT_ROOT,${hydra:runtime.cwd}}
output_dir: ${hydra:runtime.output_dir}
shared_dir: ${paths.root_dir}/../shared
