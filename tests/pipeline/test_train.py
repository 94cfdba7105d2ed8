"""`assemblycomplete train`: a tiny run end to end, its files, and a resume that continues the step count."""

from __future__ import annotations

import json

import pandas as pd
from assemblycomplete.evaluation.episode_log import read_episode

from assemblycomplete.cli.main import main

TINY = ["train.inputs=[chair_tiny_no_backrest]", "train.eval_inputs=[]", "ppo.n_envs=1", "ppo.vec_env=dummy",
        "ppo.n_steps=64", "ppo.batch_size=32", "ppo.n_epochs=1", "ppo.checkpoint_every=64", "train.eval_every=64",
        "complete.jobs=1", "train.progress=false"]


def test_train_writes_model_logs_curve_and_resumes(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--out", str(out), "--timesteps", "128", "--no-publish", "--json", "--", *TINY]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["timesteps"] == 128 and summary["tasks"] == ["chair_tiny_no_backrest"]
    for name in ("model.zip", "config.yaml", "progress.csv", "training_curve.png"):
        assert (out / name).is_file(), name
    assert any((out / "match_cache").iterdir()), "the training tasks' matches are cached"
    assert (out / "checkpoints" / "ppo_128_steps.zip").is_file()
    evals = sorted((out / "eval").glob("step_*/*.mcap"))
    assert evals and read_episode(evals[-1]).complete
    progress = pd.read_csv(out / "progress.csv")
    evals = progress[progress["eval/mean_final_s_com"].notna()]
    assert len(evals) and evals["time/total_timesteps"].notna().all()  # each evaluation at its step
    # resume: the step count goes on from the latest checkpoint
    assert main(["train", "--out", str(out), "--timesteps", "192", "--resume", "--no-publish", "--json", "--", *TINY]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert resumed["timesteps"] == 192 and resumed["resumed_from"].endswith("ppo_128_steps.zip")
    # both runs are in the run store (the tests' own), with their figures and artifacts
    from assemblycomplete.evaluation.runs import RunStore

    runs = [r for r in RunStore().records(experiment="train_ppo") if r["artifacts"].get("model") == str(out / "model.zip")]
    assert [r["metrics"]["timesteps"] for r in runs] == [128, 192] and {r["status"] for r in runs} == {"finished"}
    assert runs[1]["metrics"]["resumed_from"].endswith("ppo_128_steps.zip") and "eval_mean_final_s_com" in runs[0]["metrics"]
    assert runs[0]["artifacts"]["checkpoints"] == str(out / "checkpoints") and runs[0]["kind"] == "train"


def test_resume_without_a_checkpoint_is_a_clear_error(tmp_path, capsys):
    code = main(["train", "--out", str(tmp_path / "empty"), "--resume", "--no-publish", "--", *TINY])
    assert code == 2 and "no checkpoint to resume from" in capsys.readouterr().err


def test_bad_training_options_are_clear_errors_before_any_work(tmp_path, capsys):
    for extra, expect in ((["ppo.n_envs=0"], "ppo.n_envs must be at least 1"), (["seed=1.5"], "seed must be an integer"),
                          (["ppo.vec_env=threads"], "ppo.vec_env")):
        out = tmp_path / "bad"
        code = main(["train", "--out", str(out), "--no-publish", "--", *TINY, *extra])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith("error: ") and expect in err and "Traceback" not in err, err
        assert not out.exists()
