"""sumie toolkit: real-time sumi-e rendering of 3D meshes (preprocess, render, evaluate)."""

__version__ = "0.1.0"
