"""YAML overlays: env presets (configs/env/) and training runs (configs/train/)."""
