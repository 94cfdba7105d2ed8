"""One completion run with its side effects: progress on stderr, the outputs on disk."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from .complete import CompletionResult, run_completion
from .outputs import write_outputs


def complete_and_write(cfg: DictConfig, out_dir: str | Path, *, progress: bool = False
                       ) -> tuple[CompletionResult, dict[str, str]]:
    """Run the completion of ``cfg`` and write its outputs into ``out_dir`` (all or none)."""
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(desc="completing", unit="brick", leave=False, dynamic_ncols=True)

    def tick(rec) -> None:
        bar.update(1)
        bar.set_postfix_str(f"S_com {rec.s_com:.4f}")

    try:
        result = run_completion(cfg, progress=tick if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    outputs = write_outputs(result, out_dir)
    return result, outputs
