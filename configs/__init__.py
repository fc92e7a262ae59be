"""YAML overlays: env presets (configs/env/), the scripted controller's gains and speeds
(configs/policy/, ``--policy ebvs:configs/policy/NAME.yaml``) and training runs (configs/train/)."""
