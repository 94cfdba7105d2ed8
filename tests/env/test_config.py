"""The env's defaults are written once: EnvConfig, registered in Hydra's ConfigStore, composed by conf/env."""

from __future__ import annotations

import gymnasium as gym
from assemblycomplete.env import ENV_ID, STABILITY_MODES, EnvConfig
from assemblycomplete.env.config import CONFIG_NAME, register_configs
from hydra.core.config_store import ConfigStore
from hydra.utils import instantiate
from omegaconf import OmegaConf

from assemblycomplete.pipeline.hydra_config import compose


def test_the_default_stability_mode_is_lazy_in_code_config_and_registry():
    assert EnvConfig().stability == "lazy" and STABILITY_MODES == ("off", "lazy", "exact")
    env = gym.make(ENV_ID, grid_size=(12, 12, 12))
    assert env.unwrapped.config.stability == "lazy" and env.unwrapped.stability_protocol.lazy
    assert instantiate(compose([]).env).stability == "lazy"


def test_the_stored_node_is_the_code_defaults_and_the_yaml_adds_only_the_weights():
    register_configs()
    node = ConfigStore.instance().load(f"env/{CONFIG_NAME}.yaml").node
    assert OmegaConf.to_container(node) == {
        "_target_": "assemblycomplete.env.EnvConfig", "_convert_": "all", **EnvConfig().as_dict()
    }
    cfg = compose(["aligner.alpha=0.25", "aligner.beta=0.75"])
    built = instantiate(cfg.env)
    assert built == EnvConfig(alpha=0.25, beta=0.75)
    assert list(cfg.env) == list(node)  # the same keys, in EnvConfig's order
