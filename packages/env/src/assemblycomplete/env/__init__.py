"""Gymnasium environment, action space, action masks and reward (SPEC section 7; next milestone)."""
