"""Preprocessing: operations, recipes and the budget step, quality reports."""
