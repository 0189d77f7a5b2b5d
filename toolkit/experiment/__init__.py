"""Experiments: typed configs, cells, the runner and its workers, turntables."""
