# Beam search over whole episodes (assemblycomplete.agents.search): the `width` best partial
# episodes kept, each expanded by its `branch` actions of largest immediate reward, simulated with
# the stability mode off; the best ended path (never worse than greedy's, which is a candidate) is
# followed, and re-planned when the real environment refuses a brick. Deterministic.
_target_: assemblycomplete.agents.SearchAgent
width: 4
branch: 4
horizon: null     # at most this many bricks per plan (null: to the episode's end)
