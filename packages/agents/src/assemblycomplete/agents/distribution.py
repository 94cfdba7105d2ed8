"""A categorical distribution over the valid actions only, for 1.77 M-action masks.

sb3-contrib's ``MaskableCategorical`` sets every masked logit to -1e8 and works on all N
actions: ``exp(-1e8 - max)`` is exactly 0 in floating point, so the masked categorical *is*
the categorical over the valid actions alone. :class:`ValidActionCategorical` computes that
directly: log-probabilities, entropy, sampling and the mode from the valid actions' logits,
never materialising an ``(B, N)`` tensor. Equal to ``MaskableCategorical`` on the full mask
to float rounding (a test checks 1e-6), at a cost proportional to the number of valid actions.

Valid actions come as :class:`ValidSets`: for a batch of B states, the concatenated valid
action indices (ascending within each state) and the offsets where each state's list starts
(CSR layout) — what the compact rollout buffer stores instead of dense float masks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th


@dataclass
class ValidSets:
    """The valid actions of B states in CSR layout."""

    indices: np.ndarray
    """int64 ``(total,)``: state 0's valid actions, then state 1's, ... (ascending within each)."""
    offsets: np.ndarray
    """int64 ``(B + 1,)``: state ``b``'s actions are ``indices[offsets[b]:offsets[b + 1]]``."""

    @property
    def batch(self) -> int:
        return len(self.offsets) - 1

    @property
    def counts(self) -> np.ndarray:
        return np.diff(self.offsets)

    @classmethod
    def from_masks(cls, masks) -> ValidSets:
        """From bool masks ``(B, N)`` or ``(N,)`` (numpy or torch)."""
        if isinstance(masks, th.Tensor):
            masks = masks.detach().cpu().numpy()
        masks = np.asarray(masks)
        if masks.ndim == 1:
            masks = masks[None, :]
        lists = [np.flatnonzero(m) for m in masks.astype(bool, copy=False)]
        return cls.from_lists(lists)

    @classmethod
    def from_lists(cls, lists) -> ValidSets:
        lists = [np.asarray(v, dtype=np.int64) for v in lists]
        counts = np.array([len(v) for v in lists], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        indices = np.concatenate(lists) if lists else np.zeros(0, np.int64)
        return cls(indices.astype(np.int64, copy=False), offsets)

    @classmethod
    def coerce(cls, masks) -> ValidSets:
        return masks if isinstance(masks, ValidSets) else cls.from_masks(masks)

    def select(self, rows: np.ndarray) -> ValidSets:
        """The sets of the states ``rows``, in that order."""
        return ValidSets.from_lists([self.indices[self.offsets[r] : self.offsets[r + 1]] for r in rows])

    def segment_ids(self) -> np.ndarray:
        return np.repeat(np.arange(self.batch), self.counts)


class ValidActionCategorical:
    """The categorical distribution over each state's valid actions.

    ``logits``: the logits of those actions, concatenated as in ``sets`` (a differentiable
    tensor ``(total,)``); ``sets``: which actions they are. A state with no valid action has no
    distribution (``ValueError``)."""

    def __init__(self, logits: th.Tensor, sets: ValidSets) -> None:
        counts = sets.counts
        if (counts == 0).any():
            raise ValueError(f"state {int(np.argmax(counts == 0))} has no valid action")
        self.sets = sets
        self.logits = logits
        device = logits.device
        self.seg = th.as_tensor(sets.segment_ids(), device=device)
        self.offsets = th.as_tensor(sets.offsets, device=device)
        self.actions_index = th.as_tensor(sets.indices, device=device)
        b = sets.batch
        # the per-state sums run in float64 (they add thousands of terms; the result is cast back)
        wide = logits.double()
        with th.no_grad():
            mx = th.full((b,), -th.inf, dtype=wide.dtype, device=device)
            mx = mx.scatter_reduce(0, self.seg, wide.detach(), reduce="amax")
        total = th.zeros(b, dtype=wide.dtype, device=device).index_add(0, self.seg, th.exp(wide - mx[self.seg]))
        log_norm = th.log(total) + mx
        self._log_p_wide = wide - log_norm[self.seg]
        self.log_norm = log_norm.to(logits.dtype)
        """``logsumexp`` of each state's valid logits."""
        self.log_p = self._log_p_wide.to(logits.dtype)
        """Log-probability of every valid action (concatenated)."""

    # --- sb3 distribution API ---------------------------------------------------------
    def _positions(self, actions: th.Tensor) -> th.Tensor:
        """Where each state's action sits in the concatenated valid lists (-1: not valid)."""
        actions = actions.reshape(-1).to(th.int64)
        b = self.sets.batch
        if len(actions) != b:
            raise ValueError(f"{len(actions)} actions for {b} states")
        pos = np.empty(b, dtype=np.int64)
        a_np = actions.detach().cpu().numpy()
        for i in range(b):
            lo, hi = self.sets.offsets[i], self.sets.offsets[i + 1]
            seg = self.sets.indices[lo:hi]
            j = int(np.searchsorted(seg, a_np[i]))
            pos[i] = lo + j if j < len(seg) and seg[j] == a_np[i] else -1
        return th.as_tensor(pos, device=self.logits.device)

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        """Log-probability of one action per state. An action that is not valid gets ``-1e8``
        less the valid logits' logsumexp: about -1e8, as ``MaskableCategorical`` gives it (that
        one also subtracts the logsumexp over all the logits it was given, which this
        distribution never sees: equal to a relative 1e-6, not exactly)."""
        pos = self._positions(actions)
        ok = pos >= 0
        out = self.log_p[pos.clamp(min=0)]
        if not bool(ok.all()):
            out = th.where(ok, out, th.full_like(out, -1e8) - self.log_norm)
        return out

    def entropy(self) -> th.Tensor:
        lp = self._log_p_wide
        b = self.sets.batch
        ent = -th.zeros(b, dtype=lp.dtype, device=lp.device).index_add(0, self.seg, th.exp(lp) * lp)
        return ent.to(self.logits.dtype)

    def mode(self) -> th.Tensor:
        """The most likely valid action of each state (the lowest index on ties, as ``argmax``)."""
        out = []
        lg = self.logits.detach()
        for i in range(self.sets.batch):
            lo, hi = int(self.sets.offsets[i]), int(self.sets.offsets[i + 1])
            out.append(self.actions_index[lo + int(th.argmax(lg[lo:hi]))])
        return th.stack(out)

    def sample(self, generator: th.Generator | None = None) -> th.Tensor:
        out = []
        lp = self.log_p.detach()
        for i in range(self.sets.batch):
            lo, hi = int(self.sets.offsets[i]), int(self.sets.offsets[i + 1])
            j = th.multinomial(th.exp(lp[lo:hi]), 1, generator=generator)
            out.append(self.actions_index[lo + int(j)])
        return th.stack(out)

    def get_actions(self, deterministic: bool = False) -> th.Tensor:
        return self.mode() if deterministic else self.sample()

    def probabilities(self, state: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """``(actions, probabilities)`` of one state's valid actions."""
        lo, hi = int(self.sets.offsets[state]), int(self.sets.offsets[state + 1])
        return self.sets.indices[lo:hi].copy(), th.exp(self.log_p[lo:hi]).detach().cpu().numpy()
