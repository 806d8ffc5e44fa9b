"""Scene modules: each declares one scene and runs it with ``python -m scenarios.<name>``."""
