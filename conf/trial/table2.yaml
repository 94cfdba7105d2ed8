# One Table 2 job: `count` trials of one category. Trial t builds the query as an incomplete
# variant of the category's complete original rescaled by a factor drawn uniformly from
# factor_ranges, starts the reference (the complete original) from a uniform random yaw and
# an offset (|x|, |y| <= offset voxels, z in [0, offset / 4]), registers it onto the query and
# succeeds when IoU(aligned, ground truth) >= iou_threshold. The settings other than the category
# are the keyword defaults of assemblycomplete.protocols.table2.run_alignment_trials, stored by
# the code as option `table2_protocol`: count, factor_ranges, offset, remove (null:
# TABLE2_REMOVE[category], docs/inference.md), iou_threshold, library_seed (the category
# generator's seed), cache_dir (where generated queries are cached; table2: inside the sweep
# directory), generator (voxels: the library's occupancy without legolizing, fast; library:
# incomplete_pair). Set any of them here, in a preset or on the command line (trial.<name>).
defaults:
  - table2_protocol
  - _self_

category: chair
