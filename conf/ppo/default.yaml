# MaskablePPO hyper-parameters (assemblycomplete.agents.training.PPOConfig documents each).
# Start: the code the paper extends (gamma 0.95, lambda 0.95, ent 0.1, vf 1, lr 3e-4, clip 0.5,
# 4 epochs, n_steps 256, batch 128, 4 envs); changed, with the reason in docs/agents.md:
# ent_coef 0.1 -> 0.01 and clip_range 0.5 -> 0.2.
total_timesteps: 60000
n_envs: 4
vec_env: subproc
n_steps: 256
batch_size: 128
n_epochs: 4
learning_rate: 3.0e-4
gamma: 0.95
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.01
vf_coef: 1.0
max_grad_norm: 0.5
width: 8
context: 16
pad: 2                     # context cells around the allowed box (5, the receptive radius, makes the crop's
                           # logits the whole grid's exactly, on twice the cells; training on one task needs no more:
                           # every state of a batch shares one box, so rollout and update see the same policy)
seed: ${seed}
device: auto
torch_threads: 1
checkpoint_every: 5000
max_minutes: null          # stop after this much wall time (null: when total_timesteps are done)
