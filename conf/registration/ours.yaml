# Our registration chain (the defaults of RegistrationConfig): FPFH + RANSAC, every RANSAC pose
# projected to an upright one and turned four ways, coarse ICP on each, the best two-sided inlier
# share finished by the fine ICP stages, then a scale search. All distances in voxel units
# (1 = one stud pitch in x/y, one brick height in z). Built by hydra.utils.instantiate; every
# setting is registration.config.<name> on the command line.
_target_: assemblycomplete.inference.registration.Registration
config:
  _target_: assemblycomplete.inference.registration.RegistrationConfig
  method: ransac_icp
  upright: false            # true: rotation restricted to a yaw about z (own RANSAC + ICP, numpy)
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
  ransac_restarts: 2        # RANSAC runs (seeds seed*2+r)
  restart_selection: fitness  # fitness: coarse ICP each hypothesis, best two-sided inlier share; chamfer: full ICP each, lowest truncated Chamfer; score: full ICP each, best S_com
  selection_thresholds: null  # fitness: the inlier shares summed over these distances; null = the ICP thresholds from the last coarse stage on (2, 1, 0.6)
  ransac_max_points: 800    # clouds larger than this are downsampled for FPFH + RANSAC only
  ransac_threads: 1         # Open3D RANSAC threads; 1 = reproducible (TBB races otherwise), 0 = Open3D's default
  icp_thresholds: [4.0, 2.0, 1.0, 0.6]
  icp_max_iteration: 30
  icp_init: centroid        # where ICP starts without RANSAC: centroid alignment or identity
  icp_scaling: false        # Umeyama scale inside ICP (shrinks onto partial structures: off)
  scale_search: 5           # after ICP: try 5 rescalings in 1 +- scale_span (+ scale_refine bisection rounds)
  scale_refine: 2           # 2 rounds of +- half the spacing about the best factor (resolution 0.019)
  scale_selection: score    # score: keep the rescaling with the best S_com of its target grid; chamfer: truncated two-sided Chamfer
  scale_span: 0.15
  scale_source_weight: 0.5  # weight of the reference side in the scale-search Chamfer
  upright_hypotheses: 5000
  upright_score_subset: 1000
  yaw_flips: 4              # hypotheses per RANSAC pose: its yaw-only projection turned by 0, 90, 180, 270 degrees
  project_upright: true     # project each 3-D RANSAC pose onto the nearest yaw-only pose (objects stand on a baseplate)
  keep_full: false          # also keep the unprojected 3-D pose as a hypothesis
  refine_max_iteration: 10  # ICP iterations per stage for the hypotheses' coarse stages and the scale search
  min_points: 10
  seed: ${seed}
