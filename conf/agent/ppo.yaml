# The trained policy (MaskablePPO, fully convolutional voxel policy): argmax over the valid
# actions by default, sampling with deterministic=false. The committed checkpoint was trained
# on the incomplete chair (results/checkpoints/ppo_chair/, experiment=train_ppo).
_target_: assemblycomplete.agents.PPOAgent
checkpoint: results/checkpoints/ppo_chair/model.zip   # relative: from the working directory, else the repository
deterministic: true
device: auto
seed: ${seed}
torch_threads: 1
