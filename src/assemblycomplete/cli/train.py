"""``assemblycomplete train [--out DIR] [--resume] [--timesteps N] [--json] [-- OVERRIDES...]``.

Train the PPO agent as ``experiment=train_ppo`` says (the paper's incomplete chair, its best
library match as the target; checkpoints, SB3's CSV and TensorBoard logs and logged evaluation
episodes in DIR). ``--resume`` continues an interrupted run from its latest checkpoint, the
step count going on. Anything after ``--`` is a Hydra override, e.g. ``-- ppo.n_envs=2``.
"""

from __future__ import annotations

import argparse
import sys

from .common import CliError, integer, print_json


def register(subparsers) -> None:
    p = subparsers.add_parser("train", help="train the PPO agent (experiment=train_ppo)",
                              description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: the experiment's train.out)")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in the output folder")
    p.add_argument("--timesteps", type=integer(lo=1), default=None, metavar="N", help="total environment steps")
    p.add_argument("--no-publish", action="store_true", help="do not copy the result to results/checkpoints/")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("overrides", nargs="*", metavar="OVERRIDE", help="Hydra overrides after --")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.pipeline.config_checks import check_config
    from assemblycomplete.pipeline.hydra_config import (
        ConfigError,
        compose,
        quote,  # a user path held literally
    )
    from assemblycomplete.pipeline.tracking import tracked
    from assemblycomplete.pipeline.train import run_training

    ov = ["experiment=train_ppo"]
    if args.out:
        ov.append(f"train.out={quote(args.out)}")
    if args.timesteps is not None:
        ov.append(f"ppo.total_timesteps={args.timesteps}")
    if args.no_publish:
        ov.append("train.publish=null")
    try:
        cfg = compose(ov + list(args.overrides))
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    check_config(cfg, "train", ov + list(args.overrides))  # groups, seeds, devices, paths: before any work
    with tracked("train", cfg=cfg, overrides=ov + list(args.overrides)):  # a run of the run store (docs/tracking.md)
        summary = run_training(cfg, resume=args.resume, progress=bool(cfg.train.progress) and sys.stderr.isatty())
    if args.json:
        print_json(summary)
    else:
        print(f"trained {summary['timesteps']} steps in {summary['seconds']:.0f} s on {', '.join(summary['tasks'])}; "
              f"model {summary['model']}" + (f", published to {summary['published']}" if summary["published"] else ""))
    return 0
