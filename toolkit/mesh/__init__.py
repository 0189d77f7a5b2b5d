"""Meshes: the Mesh type, file IO, the catalogue and procedural meshes and textures."""
