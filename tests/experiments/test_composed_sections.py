"""The sections of the composed Hydra config whose defaults the code owns (``ppo``: PPOConfig;
``agent``: the agents' keyword defaults; ``trial``: the Table 2 protocol's; ``library``:
load_library's; ``matching``: the matching benchmark's) are the same as when the YAML files
restated every field: a snapshot of every experiment preset and every group choice of them."""

import json
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"
SNAPSHOT = Path(__file__).parent / "data" / "composed_sections.json"
SECTIONS = ("ppo", "agent", "trial", "library", "matching", "complete")


def section(node) -> dict:
    """``node`` resolved; where it names the Hydra run (``${hydra:...}``), as written."""
    try:
        return OmegaConf.to_container(node, resolve=True)
    except Exception:  # noqa: BLE001 - HydraConfig is set only inside a run
        return OmegaConf.to_container(node, resolve=False)


def composed(cases) -> dict:
    out = {}
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            for case in cases:
                cfg = compose(config_name="config", overrides=case.split())
                out[case] = {k: section(cfg[k]) for k in SECTIONS}
    finally:
        GlobalHydra.instance().clear()
    return out


def test_composed_sections_match_the_snapshot():
    want = json.loads(SNAPSHOT.read_text())
    got = json.loads(json.dumps(composed(list(want))))
    assert sorted(got) == sorted(want)
    for key in want:
        assert got[key] == want[key], key
