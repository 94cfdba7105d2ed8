"""The names the inference chain accepts, each default first: what the command line offers
(``assemblycomplete match``, ``complete``) and the classes check. Imports nothing, so that the
command line parses without loading NumPy, SciPy or Open3D for them."""

from __future__ import annotations

RANKINGS = ("blend", "partial", "s_com")
"""What :class:`~.matching.Matcher` ranks by: the geometric mean of the plain and the partial
``S_com`` (``blend``, the default: the partial build must fit, and the whole reference must not be
far from the query either; docs/inference.md, "Ranking"), the partial ``S_com`` with the
reference's closest partial build (:mod:`.partial`, beyond the paper), or the paper's ``S_com``
with the whole aligned reference."""

RANKING_LABELS = {"blend": "sqrt(S_com x partial S_com)", "partial": "partial S_com", "s_com": "S_com"}
"""What each ranking sorts by, as the outputs name it."""

PARTIAL_RANKINGS = ("partial", "blend")
"""The rankings that need the partial ``S_com`` (their alignments are the same: the scale search
maximises the partial score)."""

SHORTLIST = 8
"""Library objects the coarse pass keeps for full registration by default."""

METHODS = ("none", "ransac", "icp", "ransac_icp")
"""Registration stages (:attr:`~.registration.RegistrationConfig.method`), the default last."""

CHAINS = ("ours", "paper")
"""The two registration chains (:data:`~.registration.PRESETS`, in this order), ours the default."""

TARGET_SOURCES = ("library", "fitted")
"""What the completion's target is once the category and pose are chosen (``complete.target_source``):
the matched library instance as aligned, or its generator's parameters fitted to the input."""

EVIDENCE_SOURCES = ("mirror", "hypotheses")
"""The evidence the completion builds on first (``complete.evidence``; :mod:`.evidence`): the input's
own mirror planes, and the agreement of the best hypotheses."""

FUSIONS = ("product", "mix", "recognizer", "none")
"""How a matcher with a recognizer combines its category posterior with the registration scores
(:mod:`.recognizer.fusion`), the default first; ``none``: the registration scores alone."""

SHORTLIST_SOURCES = ("both", "embedding", "coarse")
"""Where a matcher with a recognizer takes its shortlist from: the recognizer's embedding and the
coarse pass interleaved (default), the embedding alone, the coarse pass alone."""
