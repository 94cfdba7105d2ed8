# Beam search over episodes with a receding horizon (assemblycomplete.agents.search): the `width` best partial
# episodes kept, each expanded by its `branch` actions of largest immediate reward, simulated with
# the stability mode off; the best ended path (never worse than greedy's, which is a candidate) is
# followed, and re-planned when the real environment refuses a brick. Deterministic.
_target_: assemblycomplete.agents.SearchAgent
width: 4
branch: 4
horizon: 6        # at most this many bricks per plan (null: to the episode's end)
commit: 3         # bricks of each plan played before planning again (null: the whole plan)
