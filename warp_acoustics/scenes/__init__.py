"""Scenes and their runs: plane-wave scenes along x (plane_wave.py, the paper's tube, duct and
pipe) and d-dimensional field scenes (field_scene.py); both run on the one solver."""
