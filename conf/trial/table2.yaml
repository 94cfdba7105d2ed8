# One Table 2 job: `count` trials of one category. Trial t builds the query as an incomplete
# variant of the category's complete original rescaled by a factor drawn uniformly from
# factor_ranges, starts the reference (the complete original) from a uniform random yaw and
# an offset, registers it onto the query and succeeds when IoU(aligned, ground truth) >= iou_threshold.
category: chair
count: 20
factor_ranges: [[0.55, 0.8], [1.25, 1.8]]
offset: 8.0               # max |offset| in x and y (voxels); z offset drawn in [0, offset / 4]
remove: null              # features removed from the query; null: TABLE2_REMOVE[category] (docs/inference.md)
iou_threshold: 0.6
library_seed: 0           # seed passed to the category generator
cache_dir: null           # where generated queries are cached (table2: inside the sweep directory)
generator: voxels         # voxels: the library's occupancy without legolizing (fast); library: incomplete_pair
