"""Files in and out: results, metrics and checkpoints (files.py), field series, animations and
probe figures (output.py), scene files (scene_file.py), progress lines and figures."""
