"""The inference sections of the composed Hydra config (registration, and the matcher with its
aligner, scaling and prefilter) are the same as before the defaults moved into the code's
dataclasses (structured configs): a snapshot of every experiment preset and every group choice,
taken from the YAML files that restated every field (every experiment preset; every registration,
scaling and method choice; every method on the paper's chain)."""

import json
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"
SNAPSHOT = Path(__file__).parent / "data" / "composed_inference_configs.json"
SECTIONS = ("registration", "matcher")


def composed() -> dict:
    out = {}
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            for case in json.loads(SNAPSHOT.read_text()):
                cfg = compose(config_name="config", overrides=case.split())
                out[case] = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in SECTIONS}
    finally:
        GlobalHydra.instance().clear()
    return out


def test_composed_inference_configs_match_the_snapshot():
    want = json.loads(SNAPSHOT.read_text())
    got = json.loads(json.dumps(composed()))
    assert sorted(got) == sorted(want)
    for key in want:
        assert got[key] == want[key], key
