"""Derived data the toolkit ships: the reference-painting profile (see README, Evaluation)."""
