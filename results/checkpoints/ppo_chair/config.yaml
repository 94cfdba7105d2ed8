seed: 0
case: null
aligner:
  _target_: assemblycomplete.inference.matching.Aligner
  scaling: ${scaling}
  registration: ${registration}
  resample: true
  ground: true
  alpha: 0.5
  beta: 0.5
  dense_below: 0
  dense_per_axis: 2
  coverage_floor: 0.9
matcher:
  _target_: assemblycomplete.inference.matching.Matcher
  aligner: ${aligner}
  ranking: partial
complete:
  input: null
  target: null
  reference: null
  truth: null
  exclude: []
  jobs: null
  out: null
  log: true
  progress: true
  time_limit: null
  match_cache: null
train:
  inputs:
  - chair_paper_no_backrest
  eval_inputs:
  - chair_paper_no_backrest
  - table_missing_leg_top
  eval_every: 5000
  out: outputs/train/ppo_chair
  publish: results/checkpoints/ppo_chair
  resume: false
  progress: true
matching:
  shard: 0
  shards: 1
scaling:
  _target_: assemblycomplete.inference.scaling.PCAScaler
  enabled: true
  eps: 1.0e-09
registration:
  _target_: assemblycomplete.inference.registration.Registration
  method: ransac_icp
  upright: false
  normal_radius: 2.5
  normal_max_nn: 30
  fpfh_radius: 5.0
  fpfh_max_nn: 100
  ransac_distance: 1.5
  ransac_n: 3
  ransac_edge_length: 0.9
  ransac_max_iteration: 20000
  ransac_confidence: 0.999
  mutual_filter: false
  ransac_restarts: 2
  restart_selection: fitness
  selection_thresholds: null
  ransac_max_points: 800
  ransac_threads: 1
  icp_thresholds:
  - 4.0
  - 2.0
  - 1.0
  - 0.6
  icp_max_iteration: 30
  icp_init: centroid
  icp_scaling: false
  scale_search: 5
  scale_refine: 2
  scale_selection: score
  scale_span: 0.15
  scale_source_weight: 0.5
  upright_hypotheses: 5000
  upright_score_subset: 1000
  yaw_flips: 4
  project_upright: true
  keep_full: false
  refine_max_iteration: 10
  min_points: 10
  seed: ${seed}
library:
  _target_: assemblycomplete.library.load_library
  include_incomplete: false
trial:
  category: chair
  count: 20
  factor_ranges:
  - - 0.55
    - 0.8
  - - 1.25
    - 1.8
  offset: 8.0
  remove: null
  iou_threshold: 0.6
  library_seed: 0
  cache_dir: null
  generator: voxels
env:
  _target_: assemblycomplete.env.EnvConfig
  _convert_: all
  grid_size:
  - 48
  - 48
  - 48
  tol: 1
  similarity_mask: true
  epsilon: 0.0
  stability: 'off'
  stability_rule: stablelego
  reward: potential
  c: 1.0
  d: 1.0
  alpha: ${aligner.alpha}
  beta: ${aligner.beta}
  inventory: 1000
  max_steps: 200
  stop_when_covered: true
agent:
  _target_: assemblycomplete.agents.GreedyAgent
ppo:
  total_timesteps: 200000
  n_envs: 4
  vec_env: subproc
  n_steps: 256
  batch_size: 128
  n_epochs: 4
  learning_rate: 0.0003
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 1.0
  max_grad_norm: 0.5
  width: 8
  context: 16
  pad: 2
  seed: ${seed}
  device: auto
  torch_threads: 1
  checkpoint_every: 5000
  max_minutes: 55
