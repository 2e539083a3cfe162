"""Tracker plug-ins: the paper's reference tracker and baselines."""
