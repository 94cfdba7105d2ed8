"""The learned partial-shape recognizer (docs/inference.md, "The recognizer").

:mod:`.frame` (the pose-normalised occupancy grid), :mod:`.network` (the CNN, torch),
:mod:`.checkpoint` (its file and digest), :mod:`.recognizer` (:class:`Recognizer`: probabilities
and embedding of a structure), :mod:`.training` (the training loop on prepared samples),
:mod:`.fusion` (the recognizer's posterior combined with the registration scores). Importing this
package does not import torch; loading a checkpoint does.
"""

from .checkpoint import DEFAULT_CHECKPOINT, Checkpoint, load
from .recognizer import Recognition, Recognizer

__all__ = ["DEFAULT_CHECKPOINT", "Checkpoint", "Recognition", "Recognizer", "load"]
