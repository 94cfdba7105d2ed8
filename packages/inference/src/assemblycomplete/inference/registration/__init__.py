"""Rigid registration of a (scaled) reference cloud onto the incomplete structure.

Stages (paper section IV-A-2), each one function below and each switchable by
:attr:`RegistrationConfig.method`:

* ``none``: the identity (the reference stays where it is);
* ``ransac``: FPFH features (:func:`fpfh_features`, Open3D's ``compute_fpfh_feature``) and
  RANSAC on feature correspondences (:func:`ransac_pose`, Open3D's
  ``registration_ransac_based_on_feature_matching`` seeded through
  ``open3d.utility.random.seed``) for a coarse pose;
* ``icp``: point-to-point ICP over several decreasing distance thresholds (:func:`icp`),
  started from the centroid alignment (``icp_init="centroid"``) or the identity;
* ``ransac_icp``: RANSAC, then the ICP cascade started from the RANSAC pose (the paper).

Beyond the paper (our chain, :data:`PRESETS` ``"ours"``): every RANSAC pose is projected onto
the nearest yaw-only pose and turned by multiples of 90 degrees (:func:`pose_hypotheses`);
the hypotheses are refined by the coarse ICP stages and the one with the best two-sided inlier
share is finished (:func:`select_pose`); a scale search after ICP keeps the rescaling the
caller's ``scorer`` (the ``S_com`` of the target grid, from
:class:`~.alignment.Aligner`) rates best (:func:`scale_search`). The paper's literal chain
(:data:`PRESETS` ``"paper"``) is one RANSAC pose, Open3D's 3-D ICP from it, no scale search.

``upright=True`` restricts the rotation to a yaw about z. Open3D has no such estimator, so
both stages are done here in numpy: RANSAC draws pairs of FPFH correspondences, fits the yaw
by a 2-D Kabsch on their xy components and the translation from their centroids, scores each
hypothesis by its inlier correspondences and refits on the inliers of the best; ICP
alternates nearest neighbours (``scipy.spatial.cKDTree``) with the same yaw-only
least-squares fit. Same seed, same pose.

All distances are in voxel units. Inputs with fewer than ``min_points`` points raise
:class:`~.pointcloud.InferenceError` before Open3D sees them; a RANSAC that finds no
consistent correspondence falls back to the centroid alignment (``result.fallback``).
"""

from .chain import Registration, RegistrationResult
from .config import PRESETS, SELECTIONS, RegistrationConfig
from .scores import Scorer

__all__ = ["PRESETS", "SELECTIONS", "Registration", "RegistrationConfig", "RegistrationResult", "Scorer"]
