# Primary config shared by every entry point in experiments/ (lightning-hydra-template style):
# one group per swappable part, experiment/ presets on top (`experiment=table2`).
defaults:
  - _self_                # first, so that the groups and experiment/ presets below override it
  - scaling: pca
  - registration: ransac_icp   # our chain (ours.yaml); registration=paper: the paper's literal chain
  - library: builtin
  - trial: table2
  - method: null          # table2 ablation rows: no_scale | ransac | icp | ransac_icp
  - env: default          # the completion environment's rules and reward
  - agent: greedy         # greedy | random | ppo
  - ppo: default          # MaskablePPO hyper-parameters (training)
  - experiment: null

seed: 0
case: null                # a library object to complete, by name (experiments/complete.py makes its file complete.input)

# The paper's inference chain for one reference; built with hydra.utils.instantiate.
aligner:
  _target_: assemblycomplete.inference.alignment.Aligner
  scaling: ${scaling}
  registration: ${registration}
  resample: true        # resample the scaled reference to one point per unit cell before FPFH
  ground: true          # the target grid stands on the incomplete structure's lowest layer
  alpha: 0.5            # S_com weights
  beta: 0.5
  dense_below: 0        # > 0: incomplete structures under this many voxels are registered at 2x2x2 points per voxel
  dense_per_axis: 2
  coverage_floor: 0.9   # scale search: rescalings whose target grid covers < 90 % of the query's voxels lose (S_com - 1)
  standing: true        # partial S_com: only partial builds whose every piece reaches the query's lowest layer

matcher:
  _target_: assemblycomplete.inference.matching.Matcher
  aligner: ${aligner}
  ranking: blend        # blend: sqrt(S_com x partial S_com) (beyond the paper); partial: S_com with each reference's closest partial build; s_com: the paper's
  shortlist: 8          # objects the coarse pass keeps for full registration; 0 = register every object (the full search)
  from_coarse: true     # start each full registration from the object's coarse pose (false: the paper's PCA start)
  n_jobs: 1
  prefilter:            # the coarse pass over the whole library (inference/prefilter.py)
    _target_: assemblycomplete.inference.prefilter.Prefilter
    cap: 3.0            # voxels: both sides' distances are capped here
    keep_distance: 1.5  # a reference feature counts as built when its points lie this close to the query on average
    scales: [1.0, 1.15, 1.3]  # factors on the smallest scale whose box holds the query's
    aspect: 1.6         # footprint and height may also be fitted on their own, their ratio within this of the reference's
    max_scale: 3.0      # scales above this are not tried
    max_points: 250     # sample points per reference (blocks of cells for large ones)

# The main job (assemblycomplete complete / experiments/complete.py): what to complete and where
# the outputs go. The target is the best library match unless `target` or `reference` says otherwise.
complete:
  input: null             # the incomplete structure: native .json, LDraw .ldr/.mpd, StableLego .json, BrickGPT .txt
  target: null            # a target model in the input file's frame (instead of matching)
  reference: null         # a library object to align onto the input (instead of matching the whole library)
  truth: null             # the complete original, where known (default: from a library variant's metadata)
  exclude: []             # library objects left out of the match
  jobs: null              # matcher worker processes (null: the CPU count, at most 8)
  out: null               # output folder (null: outputs/complete/<input name>)
  log: true               # write the MCAP episode log beside the outputs
  progress: true          # a progress bar on stderr for long episodes
  time_limit: null        # seconds of wall clock for the case (match + set-up + episode); past it the run stops, timed_out
  match_cache: null       # a directory: the match of each input is computed once and shared (sweeps set it)
  ldraw_library: null     # LDraw parts library for parts beyond the 8 bricks (fixed parts; null: $LDRAWDIR, else /usr/share/ldraw)
  instructions: false     # also write building instructions (instructions.html, a picture per step) into `out`
  renderer: auto          # the instructions' pictures: auto (LeoCAD where installed), leocad, builtin (matplotlib)
  bricks_per_step: null   # added bricks per instruction step, in build order (null: a layer at a time)

# Training the PPO agent (assemblycomplete train / experiments/train.py experiment=train_ppo).
train:
  inputs: [chair_paper_no_backrest]   # library names or model files; targets are their library matches
  eval_inputs: []                     # evaluation episodes on these too (default: the training inputs)
  eval_every: 5000                    # a logged deterministic episode per eval input every this many steps
  out: outputs/train/ppo              # checkpoints, SB3 logs (CSV, TensorBoard), evaluation logs
  publish: null                       # copy model.zip, config.yaml, progress.csv, training_curve.png here
  resume: false                       # continue from the latest checkpoint in `out` (the step count goes on)
  progress: true                      # a progress bar on stderr

# The run store every run is recorded in (docs/tracking.md): null = $ASSEMBLYCOMPLETE_RUNS, else runs/
# in the working directory. On a cluster, an absolute path on the shared file system.
tracking:
  store: null

# Where a job writes metrics.json: its own Hydra output directory.
hydra:
  callbacks:
    runs:                 # at the end of a multirun (after the tables): exit 1 if a job failed, naming it
      _target_: assemblycomplete.pipeline.tracking.SweepStatus
  job:
    chdir: false
  run:
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}

# The matching benchmark (experiments/match_accuracy.py): the queries shard::shards of each variant.
matching:
  variants: [family_out, cuts, foreign]
  shard: 0
  shards: 1
