# Local parallel runs: python experiments/sweep.py -m experiment=table2 hydra/launcher=joblib
# (n_jobs: -1 = every core; hydra.launcher.n_jobs=2 to share the machine)
_target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
n_jobs: -1
backend: null
prefer: processes
require: null
verbose: 0
timeout: null
pre_dispatch: 2*n_jobs
batch_size: auto
temp_folder: null
max_nbytes: null
mmap_mode: r
