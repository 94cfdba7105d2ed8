# Uniform over the valid actions, seeded.
_target_: assemblycomplete.agents.RandomAgent
seed: ${seed}
