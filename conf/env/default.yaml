# The completion environment (assemblycomplete.env.EnvConfig; every field is documented there).
_target_: assemblycomplete.env.EnvConfig
_convert_: all
grid_size: [48, 48, 48]   # the paper's workspace: 8*2*48*48*48 = 1,769,472 actions
tol: 1                    # boundary rule: footprint within 1 cell (Chebyshev) of the target
similarity_mask: true     # a placement must raise S_com to the target ...
epsilon: 0.0              # ... by more than this
stability: lazy           # off | lazy (check the chosen action; exact) | exact (check every candidate)
stability_rule: stablelego     # stablelego (the force model's verdict) | lower_bound (some equilibrium holds; faster)
reward: potential         # potential: Phi(s') - Phi(s), Phi = c*overlap/|T| + d*S_com; paper: c*|V∩T| + d*S_com
c: 1.0
d: 1.0
alpha: ${aligner.alpha}   # S_com weights, shared with inference
beta: ${aligner.beta}
inventory: 1000           # bricks of each type (or a mapping {"2x4": 50, ...})
max_steps: 2000           # truncate after this many placed bricks
stop_when_covered: true
