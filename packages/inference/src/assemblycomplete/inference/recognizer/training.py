"""Training the recognizer's network on prepared samples (:class:`Samples`).

:func:`train` runs mini-batch Adam on the cross-entropy of the categories, plus (weight
``instance_weight``) the cross-entropy of the object each sample was cut from, through a second
linear layer on the embedding that is dropped afterwards: it makes the embedding tell objects
apart within a category, which the shortlist by embedding needs. Each batch is turned and mirrored
at random (one of :data:`.frame.D4` per sample: the network is trained on one grid,
:meth:`~.network.RecognizerNet.embed` averages all eight at inference). After the last epoch the
softmax temperature is fitted on the validation samples (the log-likelihood over a grid of
temperatures), so that stated probabilities match observed accuracy on objects the network did
not train on. Everything is seeded (``TrainSettings.seed``), on one thread by default.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from .frame import D4


@dataclass
class TrainSettings:
    epochs: int = 12
    batch: int = 64
    lr: float = 2e-3
    weight_decay: float = 1e-4
    width: int = 16
    embedding: int = 64
    instance_weight: float = 0.3
    label_smoothing: float = 0.05
    seed: int = 0
    threads: int = 1

    def __post_init__(self) -> None:
        for name in ("epochs", "batch", "width", "embedding", "threads"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"recognizer training: {name} must be at least 1, got {getattr(self, name)}")
        if not (self.lr > 0 and self.weight_decay >= 0 and self.instance_weight >= 0 and 0 <= self.label_smoothing < 1):
            raise ValueError("recognizer training: lr must be positive, weight_decay, instance_weight and "
                             "label_smoothing non-negative (label_smoothing below 1)")


@dataclass
class Samples:
    """Prepared samples: grids packed to bits (``np.packbits`` of ``(n, R, R, R)`` bools, per sample),
    shape features, category and source-object indices."""

    bits: np.ndarray
    features: np.ndarray
    labels: np.ndarray
    sources: np.ndarray
    resolution: int

    def __len__(self) -> int:
        return len(self.labels)

    def grids(self, idx: np.ndarray) -> np.ndarray:
        r = self.resolution
        return np.unpackbits(self.bits[idx], axis=1, count=r**3).reshape(len(idx), 1, r, r, r).astype(np.float32)


def _turned(x, rng: np.random.Generator):
    import torch

    from .network import d4_torch

    choice = rng.integers(len(D4), size=x.shape[0])
    out = torch.empty_like(x)
    for j, (k, m) in enumerate(D4):
        sel = np.flatnonzero(choice == j)
        if len(sel):
            out[sel] = d4_torch(x[sel], k, m)
    return out


def evaluate(net, samples: Samples, batch: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Logits ``(n, categories)`` (eight turns and mirrors averaged) and embeddings of ``samples``."""
    import torch

    net.eval()
    logits, embs = [], []
    with torch.no_grad():
        for i in range(0, len(samples), batch):
            idx = np.arange(i, min(i + batch, len(samples)))
            e, z = net(torch.from_numpy(samples.grids(idx)), torch.from_numpy(samples.features[idx]))
            logits.append(z.double().numpy())
            embs.append(e.double().numpy())
    return np.concatenate(logits), np.concatenate(embs)


def fit_temperature(logits: np.ndarray, labels: np.ndarray) -> float:
    """The softmax temperature (0.5 .. 5, steps of 0.05) with the highest log-likelihood of ``labels``."""
    best, best_ll = 1.0, -np.inf
    for t in np.arange(0.5, 5.0001, 0.05):
        z = logits / t
        z = z - z.max(axis=1, keepdims=True)
        ll = float((z[np.arange(len(labels)), labels] - np.log(np.exp(z).sum(axis=1))).mean())
        if ll > best_ll + 1e-12:
            best, best_ll = float(round(t, 2)), ll
    return best


def _epoch(net, inst, opt, samples: Samples, s: TrainSettings, rng, step: Callable[[int], None] | None) -> tuple[float, float]:
    import torch
    import torch.nn.functional as F

    net.train()
    order = rng.permutation(len(samples))
    total, correct, seen = 0.0, 0, 0
    for i in range(0, len(order), s.batch):
        idx = np.sort(order[i: i + s.batch])
        if len(idx) < 2:  # batch norm needs two
            continue
        x = _turned(torch.from_numpy(samples.grids(idx)), rng)
        f = torch.from_numpy(samples.features[idx])
        y = torch.from_numpy(samples.labels[idx])
        e, z = net(x, f, symmetric=False)
        loss = F.cross_entropy(z, y, label_smoothing=s.label_smoothing)
        if inst is not None and s.instance_weight > 0:
            loss = loss + s.instance_weight * F.cross_entropy(inst(e), torch.from_numpy(samples.sources[idx]))
        opt.zero_grad()
        loss.backward()
        opt.step()
        total += float(loss.detach()) * len(idx)
        correct += int((z.argmax(dim=1) == y).sum())
        seen += len(idx)
        if step is not None:
            step(len(idx))
    return total / max(seen, 1), correct / max(seen, 1)


def train(train_set: Samples, val_set: Samples | None, categories: int, settings: TrainSettings | None = None, *,
          step: Callable[[int], None] | None = None, epoch_done: Callable[[dict], None] | None = None):
    """The trained network (eval mode), the per-epoch curves and the fitted temperature.

    ``step(n)`` is called after every batch of ``n`` samples (a progress bar), ``epoch_done(row)``
    after every epoch with its row of the curves."""
    import torch
    import torch.nn.functional as F

    from .network import RecognizerNet

    s = settings or TrainSettings()
    torch.set_num_threads(s.threads)
    torch.manual_seed(s.seed)
    rng = np.random.default_rng(s.seed)
    net = RecognizerNet(categories, width=s.width, embedding=s.embedding)
    n_src = int(train_set.sources.max()) + 1 if len(train_set) else 1
    inst = torch.nn.Linear(s.embedding, n_src) if s.instance_weight > 0 else None
    params = list(net.parameters()) + (list(inst.parameters()) if inst is not None else [])
    opt = torch.optim.AdamW(params, lr=s.lr, weight_decay=s.weight_decay)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=s.lr, total_steps=max(1, s.epochs * -(-len(train_set) // s.batch)))
    curves = []
    t0, c0 = time.perf_counter(), time.process_time()
    for epoch in range(1, s.epochs + 1):
        loss, acc = _epoch(net, inst, opt, train_set, s, rng, _stepping(sched, step))
        row = {"epoch": epoch, "train_loss": loss, "train_accuracy": acc}
        if val_set is not None and len(val_set):
            logits, _ = evaluate(net, val_set)
            y = torch.from_numpy(val_set.labels)
            row["val_loss"] = float(F.cross_entropy(torch.from_numpy(logits), y))
            row["val_accuracy"] = float((logits.argmax(axis=1) == val_set.labels).mean())
        row["seconds"] = time.perf_counter() - t0
        row["cpu_seconds"] = time.process_time() - c0
        curves.append(row)
        if epoch_done is not None:
            epoch_done(row)
    temperature = 1.0
    if val_set is not None and len(val_set):
        logits, _ = evaluate(net, val_set)
        temperature = fit_temperature(logits, val_set.labels)
    net.eval()
    return net, curves, temperature


def _stepping(sched, step):
    def on_batch(n: int) -> None:
        if sched.last_epoch + 1 < sched.total_steps:
            sched.step()
        if step is not None:
            step(n)

    return on_batch


def settings_record(s: TrainSettings) -> dict:
    return asdict(s)
