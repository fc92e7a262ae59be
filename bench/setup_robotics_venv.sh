#!/usr/bin/env bash
# Builds the separate virtual environment that bench/bench_fetch.py runs in.
#
# Gymnasium-Robotics' Fetch envs work with mujoco 3.3.0 and fail with the 3.17 and 4.x that
# ebvs-gym uses, so the comparison runs in a venv of its own (.venv-robotics, git-ignored).
# Gymnasium is pinned to the main venv's version (gymnasium-robotics 1.4 needs >= 1.2), so the
# two benches differ only in the env and the simulator under it.
#
# Usage: bash bench/setup_robotics_venv.sh [VENV_DIR]   (default: .venv-robotics at the repo root)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${1:-$root/.venv-robotics}"
python="${PYTHON:-python3.11}"

if [[ ! -x "$venv/bin/python" ]]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet \
    "mujoco==3.3.0" "gymnasium==1.4.0" "gymnasium-robotics==1.4.2"

# Smoke check: the env is registered and renders headless.
echo "$venv:"
MUJOCO_GL=egl "$venv/bin/python" - <<'EOF'
import gymnasium as gym
import gymnasium_robotics
import mujoco

gym.register_envs(gymnasium_robotics)
env = gym.make("FetchPickAndPlace-v4", render_mode="rgb_array", width=240, height=180)
env.reset(seed=0)
frame = env.render()
env.close()
assert frame.shape == (180, 240, 3), frame.shape
print(f"ready: mujoco {mujoco.__version__}, gymnasium {gym.__version__}, "
      f"gymnasium-robotics {gymnasium_robotics.__version__}")
EOF
