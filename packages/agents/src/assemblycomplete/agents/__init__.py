"""MaskablePPO agent, policy network, greedy and random baselines (next milestone)."""
