"""Scoring: matching, per-axis errors, CLEAR/Identity/HOTA, occlusion recovery."""
