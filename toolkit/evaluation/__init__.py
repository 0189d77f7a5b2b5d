"""Evaluation: metrics, line truth, painting-likeness, references (no GL in the metrics)."""
