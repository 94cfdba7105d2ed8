# Primary config shared by every entry point in experiments/ (lightning-hydra-template style):
# one group per swappable part, experiment/ presets on top (`experiment=table2`).
defaults:
  - inference_defaults    # the aligner's, matcher's and prefilter's defaults, from the code (inference/configs.py)
  - protocols_defaults    # the matching benchmark's defaults (`matching`), from the code (protocols/configs.py)
  - completion_defaults   # the fitted target's (`fit`), the mirror planes' (`mirror`) and the evidence's (`agreement`) options, from the code (pipeline/configs.py)
  - _self_                # then this file, so that the groups and experiment/ presets below override it
  - scaling: pca          # PCAScaler's defaults (built in the code); scaling=none: no scaling
  - registration: ransac_icp   # our chain (option `ours`: RegistrationConfig's defaults); registration=paper: the paper's literal chain
  - library: builtin
  - trial: table2
  - method: null          # table2 ablation rows: no_scale | ransac | icp | ransac_icp
  - env: default          # the completion environment's rules and reward
  - agent: greedy         # greedy | random | ppo
  - ppo: default          # MaskablePPO hyper-parameters (training)
  - experiment: null

seed: 0
case: null                # a library object to complete, by name (experiments/complete.py makes its file complete.input)

# The paper's inference chain for one reference; built with hydra.utils.instantiate. Only the
# wiring is written here: every other setting is the class's keyword default (Aligner, Matcher,
# Prefilter), stored by inference/configs.py as `inference_defaults`, and is set here or on the
# command line as aligner.<name>, matcher.<name>, matcher.prefilter.<name> (docs/inference.md).
aligner:
  scaling: ${scaling}
  registration: ${registration}

matcher:
  aligner: ${aligner}
  recognizer: default     # the committed learned recognizer, fused with the registration scores (null: the registration scores alone); docs/inference.md, "The recognizer"

# The main job (assemblycomplete complete / experiments/complete.py): what to complete and where
# the outputs go. The target is the best library match unless `target` or `reference` says otherwise.
complete:
  input: null             # the incomplete structure: native .json, LDraw .ldr/.mpd, StableLego .json, BrickGPT .txt
  target: null            # a target model in the input file's frame (instead of matching)
  reference: null         # a library object to align onto the input (instead of matching the whole library)
  truth: null             # the complete original, where known (default: from a library variant's metadata)
  inventory: null         # the bricks the builder owns: a BrickLink XML inventory or wanted list, a parts.csv, or a part,colour,count CSV (null: env.inventory); docs/completion.md
  exclude: []             # library objects left out of the match
  alternatives: 0         # report the match's best this many categories (each its best object, probability, registration score) in the summary, metrics.json and --json (0: none; at most matcher.shortlist); docs/completion.md
  build_alternatives: true  # with alternatives K: also complete the input toward each of those K categories' best object, into alternatives/<rank>_<category>/ with alternatives/contact_sheet.png (false: report them only)
  low_confidence: 0.5     # below this probability of the best category the summary says the category is uncertain and names the runner-up (the probabilities are calibrated: below 0.5 the best is more likely wrong than right)
  jobs: null              # matcher worker processes (null: the CPU count, at most 8: Matcher.worker_count)
  out: null               # output folder (null: outputs/complete/<input name>)
  log: true               # write the MCAP episode log beside the outputs
  progress: true          # a progress bar on stderr for long episodes
  time_limit: null        # seconds of wall clock for the case (match + set-up + episode); past it the run stops, timed_out
  match_cache: null       # a directory: the match of each input is computed once and shared (sweeps set it)
  ldraw_library: null     # LDraw parts library for parts beyond the 8 bricks (fixed parts; null: $LDRAWDIR, else /usr/share/ldraw)
  instructions: false     # also write building instructions (instructions.html, a picture per step) into `out`
  renderer: auto          # the instructions' pictures: auto (LeoCAD where installed), leocad, builtin (matplotlib)
  bricks_per_step: null   # added bricks per instruction step, in build order (null: a layer at a time)
  target_source: fitted   # what the target is once the category and pose are chosen: library (the matched instance, aligned), fitted (its generator's parameters fitted to the input)
  evidence: [mirror, hypotheses]  # what the completion builds first: mirror (the input's own mirror planes), hypotheses (what the best targets of the ranking agree on); docs/evidence.md
  hypotheses: 3           # with evidence `hypotheses`: the best this many targets of the ranking (the best one included)
  evidence_tol: 0         # with evidence: the boundary rule's tolerance while the agreed cells are built (0: a brick lies wholly on them)
  beyond_evidence: false  # with evidence: after the agreed cells, go on towards the target while the similarity to it improves (false: stop at the evidence)
  repair: true            # an input that does not stand: columns under the collapse, else a few bricks taken off (never more than collapse or hang on them), completed and put back (docs/completion.md); false: only add (the paper)
  repair_supports: true   # the repair may add columns under the collapse where the target holds none (false: only take bricks off)
  repair_checks: 32       # the most stability analyses each search of the repair (columns; bricks to take off) runs
  repair_share: 0.2       # and none once they have used this share of the run's seconds so far (with a time limit, the first attempt leaves this share of it)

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

# The matching benchmark (experiments/match_accuracy.py) runs the queries shard::shards of each
# query set: its section `matching` (query_sets: every one of family_out | cuts | foreign; shard 0
# of 1 shard) is stored by the code as `protocols_defaults` (protocols/configs.py), and set in the
# experiment presets or on the command line as matching.<name>.
