"""Metrics, MCAP episode logs, Rerun recordings and table builders (next milestone)."""
