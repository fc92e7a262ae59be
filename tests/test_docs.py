"""The user's guide: the README's quick-start runs as written, its id table is the registry's,
and the documentation site builds with ``mkdocs build --strict`` (every link, picture and API
reference resolves)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import ebvs_gym

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
QUICK_START = "<!-- quick-start -->"


def quick_start_blocks(text: str) -> list[str]:
    """The fenced ```python blocks that follow a ``<!-- quick-start -->`` marker, in order."""
    pattern = re.escape(QUICK_START) + r"\s*\n```python\n(.*?)\n```"
    return re.findall(pattern, text, flags=re.S)


def test_readme_marks_its_quick_start():
    blocks = quick_start_blocks(README.read_text())
    assert len(blocks) == 3  # gym.make and a loop; the scripted controller; SB3
    assert 'gym.make("ebvs_gym/EBVSPick-v1", obs_mode="features")' in blocks[0]
    assert "import ebvs_gym" in blocks[0]
    assert "policy = EBVSPolicy.from_env(env)" in blocks[1]


def test_readme_quick_start_runs_as_written(tmp_path):
    pytest.importorskip("stable_baselines3")
    # One script, the blocks in order (later ones use the first's imports), run in a fresh
    # interpreter from an empty folder: what a user who pastes them gets.
    script = tmp_path / "quick_start.py"
    script.write_text("\n\n".join(quick_start_blocks(README.read_text())) + "\n")
    env = {**os.environ, "MUJOCO_GL": "egl"}
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    # The controller's episode prints its success first.
    assert "True" in result.stdout.splitlines()[-1], result.stdout


def _readme_id_rows() -> dict[str, list[str]]:
    rows = {}
    for line in README.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and re.fullmatch(r"`ebvs_gym/EBVS\w+-v\d+`", cells[0]):
            rows[cells[0].strip("`")] = cells[1:]
    return rows


def test_readme_id_table_is_the_registry():
    rows = _readme_id_rows()
    assert sorted(rows) == sorted(ebvs_gym.ENV_IDS)
    for env_id, (features, state, surfaces, entries, action, episode) in rows.items():
        max_steps = ebvs_gym._ENV_SPECS[env_id][1]
        assert episode.startswith(f"{max_steps} steps"), (env_id, episode)
        for mode, cell in (("features", features), ("state", state), ("surfaces", surfaces)):
            env = gym.make(env_id, obs_mode=mode)
            try:
                space = env.observation_space
                assert f"{tuple(space.shape)}" in cell, (env_id, mode, cell)
                assert f"{env.action_space.shape}" in action
                period = env.unwrapped.config.control_period_s
            finally:
                env.close()
            seconds = max_steps * period
            assert f"({seconds:g} s)" in episode, (env_id, episode)
        env = gym.make(env_id, obs_mode="dict")
        try:
            assert sorted(e.strip() for e in entries.split(",")) == sorted(
                env.observation_space.spaces
            )
        finally:
            env.close()


def test_site_builds_strict(tmp_path):
    pytest.importorskip("mkdocstrings", reason="the docs extra: pip install -e '.[docs]'")
    mkdocs = Path(sys.executable).parent / "mkdocs"
    env = {**os.environ, "MUJOCO_GL": "egl", "NO_MKDOCS_2_WARNING": "1"}
    result = subprocess.run(
        [str(mkdocs), "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-5000:]
    site = tmp_path / "site"
    # A page per registered id, from its docstring, and every preset of the registry.
    from ebvs_gym.envs.config import preset_names

    for env_id in ebvs_gym.ENV_IDS:
        page = (site / "envs" / env_id.split("/")[-1] / "index.html").read_text()
        assert "Action Space" in page and "Version History" in page, env_id
    presets = (site / "presets" / "index.html").read_text()
    for name in preset_names():
        assert f'id="{name}"' in presets, name
    api = (site / "api" / "policies" / "index.html").read_text()
    assert 'id="ebvs_gym.policies.EBVSPolicy.from_env"' in api


def test_every_picture_is_on_a_page():
    """Each picture under docs/img/ is shown by the README or a page of docs/: none was lost
    when the README's notebook moved to the guide's pages."""
    text = README.read_text().replace("](docs/img/", "](img/")
    text += "".join(p.read_text() for p in (ROOT / "docs").glob("*.md"))
    shown = set(re.findall(r"!\[[^\]]*\]\(img/([^)\s]+)\)", text))
    pictures = {p.name for p in (ROOT / "docs" / "img").iterdir() if p.suffix == ".png"}
    assert pictures <= shown, sorted(pictures - shown)
