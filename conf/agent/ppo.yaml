# The trained policy (MaskablePPO, fully convolutional voxel policy): argmax over the valid
# actions by default, sampling with deterministic=false. The committed checkpoint was trained
# on the incomplete chair (results/checkpoints/ppo_chair/, experiment=train_ppo). The other
# settings (deterministic, device, seed: the top-level seed, torch_threads) are PPOAgent's keyword
# defaults, stored by the code as option `ppo_agent` (assemblycomplete.agents.configs).
defaults:
  - ppo_agent
  - _self_

checkpoint: results/checkpoints/ppo_chair/model.zip   # relative: from the working directory, else the repository
