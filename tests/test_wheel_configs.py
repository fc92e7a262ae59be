"""The shipped configs resolve by name from a built wheel, outside the clone: ``--policy
ebvs:fast``, ``ebvs-train ppo_reach_v1_features``, ``--config noisy``; a path wins over a name."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from ebvs_gym.configs import config_path, shipped_names

from ebvs_gym.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "ebvs_gym", "train", "policies", "configs")


@pytest.fixture(scope="module")
def unpacked_wheel(tmp_path_factory) -> tuple[Path, list[str]]:
    """The package built as a wheel from a copy of its sources (so the clone's build/ stays
    untouched), unpacked as pip would install it: (its folder, the wheel's file names)."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"
    source.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pyc*"))
        else:
            shutil.copy(ROOT / name, source / name)
    build = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
             "-w", str(tmp / "dist"), str(source)]  # fmt: skip
    run = subprocess.run(build, capture_output=True, text=True, cwd=tmp)
    assert run.returncode == 0, run.stderr
    (wheel,) = (tmp / "dist").glob("ebvs_gym-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        archive.extractall(tmp / "site")
        return tmp / "site", archive.namelist()


def test_the_wheel_ships_every_config(unpacked_wheel):
    _, files = unpacked_wheel
    for kind in ("env", "policy", "train"):
        shipped = sorted(p.name for p in (ROOT / "configs" / kind).glob("*.yaml"))
        assert shipped
        assert (
            sorted(Path(f).name for f in files if f.startswith(f"ebvs_gym/configs/{kind}/"))
            == shipped
        ), kind


def test_configs_resolve_by_name_from_the_wheel_outside_the_clone(unpacked_wheel, tmp_path):
    site, _ = unpacked_wheel
    check = (
        "import pathlib\n"
        "import ebvs_gym.train.config as train_config\n"
        f"site = pathlib.Path({str(site)!r})\n"
        "assert pathlib.Path(train_config.__file__).is_relative_to(site), train_config.__file__\n"
        "from ebvs_gym.train.agents import scripted_config\n"
        "from ebvs_gym.train.config import load_train_config\n"
        "from ebvs_gym.envs.config import load_env_config\n"
        "assert scripted_config('ebvs:fast').explore_speed_m_s == 0.5, 'fast'\n"
        "assert scripted_config('ebvs:configs/policy/fast.yaml') == scripted_config('ebvs:fast')\n"
        "cfg = load_train_config('ppo_reach_v1_features', ['total_steps=7'])\n"
        "assert (cfg.name, cfg.total_steps) == ('ppo_reach_v1_features', 7)\n"
        "assert load_env_config('noisy').dvs != load_env_config(None).dvs\n"
        "noisy = load_env_config('configs/env/noisy.yaml')  # the clone's path, outside it\n"
        "assert noisy == load_env_config('noisy'), 'configs/env/noisy.yaml'\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", check],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(site)},
    )
    assert run.returncode == 0, run.stderr


def test_a_path_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fast").write_text("gain_per_s: 1.0\n")
    assert config_path("policy", "fast") == Path("fast")
    assert config_path("policy", "fast.yaml").parent.name == "policy"  # no fast.yaml here
    (tmp_path / "fast.yaml").write_text("gain_per_s: 1.0\n")
    assert config_path("policy", "fast.yaml") == Path("fast.yaml")
    assert "fast" in shipped_names("policy")
    says = "neither a YAML file nor a shipped training config; shipped training configs: bc_"
    with pytest.raises(ConfigError, match=says):
        config_path("train", "ppo_nothing")
    with pytest.raises(ConfigError, match=r"config file x/fast.yaml does not exist \(shipped"):
        config_path("policy", "x/fast.yaml")
