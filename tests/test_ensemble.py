"""An ensemble of trained agents: the mean of their actions, and what it refuses."""

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from ebvs_gym.train.agents import PolicyError, ensemble_members, load_policy
from ebvs_gym.train.compare import policy_label, training

import ebvs_gym  # noqa: F401  (registers the ids)

AGENTS = Path(__file__).parents[1] / "docs" / "agents"
PLACE = "ebvs_gym/EBVSPickAndPlace-v1"
SEED2, SEED0, SEED1 = (
    f"ppo:{AGENTS / name / 'best_model.zip'}"
    for name in ("bc_place_v1_features", "bc_place_v1_features_seed0", "bc_place_v1_features_seed1")
)


def ensemble(tmp_path: Path, *members: str, name: str = "members.yaml") -> str:
    path = tmp_path / name
    path.write_text("members:\n" + "".join(f"  - {m}\n" for m in members))
    return f"ensemble:{path}"


@pytest.fixture(scope="module")
def env():
    env = gym.make(PLACE, shape="pentagon", obs_mode="features")
    yield env
    env.close()


def observations(env, n: int = 6) -> np.ndarray:
    """The reset's observation, then random ones in the space (the mean must hold anywhere)."""
    env.observation_space.seed(3)
    first = env.reset(seed=0)[0]
    return np.stack([first, *(env.observation_space.sample() for _ in range(n - 1))])


def test_an_ensemble_acts_the_mean_of_its_members(tmp_path, env):
    members = [load_policy(spec, env) for spec in (SEED2, SEED0, SEED1)]
    mean = load_policy(ensemble(tmp_path, SEED2, SEED0, SEED1), env)
    for obs in observations(env):
        alone = np.stack([m.predict(obs[None], deterministic=True)[0][0] for m in members])
        got = mean.predict(obs[None], deterministic=True)[0][0]
        assert got.dtype == alone.dtype and got.shape == env.action_space.shape
        np.testing.assert_allclose(got, alone.astype(np.float64).mean(axis=0), atol=1e-6)
        assert not np.allclose(alone[0], alone[1], atol=1e-3)  # the members differ
    twice = load_policy(ensemble(tmp_path, SEED0, SEED0, name="twice.yaml"), env)
    for obs in observations(env):
        np.testing.assert_array_equal(
            twice.predict(obs[None], deterministic=True)[0],
            members[1].predict(obs[None], deterministic=True)[0],
        )


def test_the_shipped_ensemble_names_the_shipped_seeds():
    spec = f"ensemble:{AGENTS / 'bc_place_v1_features_ensemble' / 'members.yaml'}"
    resolved = [Path(m.split(":", 1)[1]).resolve() for m in ensemble_members(spec)]
    assert resolved == [Path(s.split(":", 1)[1]).resolve() for s in (SEED2, SEED0, SEED1)]
    assert policy_label(spec) == "ensemble bc_place_v1_features_ensemble"


@pytest.mark.parametrize(
    ("suffix", "seeds"), [("", {0, 1, 2}), ("_3to5", {3, 4, 5}), ("_6to8", {6, 7, 8})]
)
def test_each_shipped_six_student_ensemble_is_its_seeds_of_both_demonstration_sets(suffix, seeds):
    """docs/learning.md's three seeds of the six-student ensemble: each holds its three seeds
    cloned on the controller's demonstrations and the same three on the teacher's."""
    spec = f"ensemble:{AGENTS / f'bc_place_v1_features_ensemble6{suffix}' / 'members.yaml'}"
    runs = []
    for member in ensemble_members(spec):
        config = yaml.safe_load((Path(member.split(":", 1)[1]).parent / "config.yaml").read_text())
        runs.append((config["pretrain"]["dataset"], config["seed"]))
    datasets = {"ebvs/place-v1-mixed-features-v0", "ebvs/place-v1-teacher-mixed-features-v0"}
    assert sorted(runs) == sorted((d, s) for d in datasets for s in seeds)


def test_an_ensembles_training_is_its_members_together(tmp_path):
    steps, wall = zip(*(training(s) for s in (SEED2, SEED0)), strict=True)
    got = training(ensemble(tmp_path, SEED2, SEED0))
    assert got == (
        f"{sum(int(s.replace(',', '')) for s in steps):,}",
        f"{sum(float(w) for w in wall):.1f}",
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("members: [ppo:a.zip]\n", "two or more"),
        ("- ppo:a.zip\n- ppo:b.zip\n", "a mapping with one key, members"),
        ("members: [ppo:a.zip, ppo:b.zip]\nweights: [1, 2]\n", "a mapping with one key"),
        ("members: [ppo:a.zip, ebvs]\n", "member 'ebvs' is not ALGO:PATH"),
        ("members: [ppo:a.zip, 'ebvs:configs/policy/fast.yaml']\n", "is not a trained agent"),
        ("members: [ppo:a.zip, 3]\n", "member 3 is not ALGO:PATH"),
        ("members: [ppo:a.zip, {x: 1}\n", "is not YAML"),
    ],
)
def test_a_malformed_ensemble_is_named(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(PolicyError, match=message):
        ensemble_members(f"ensemble:{path}")


def test_an_ensemble_refuses_what_it_cannot_load(tmp_path, env):
    with pytest.raises(PolicyError, match="no ensemble file at"):
        load_policy(f"ensemble:{tmp_path / 'none.yaml'}", env)
    missing = ensemble(tmp_path, SEED0, f"ppo:{tmp_path / 'gone.zip'}", name="missing.yaml")
    with pytest.raises(PolicyError, match="no trained model at"):
        load_policy(missing, env)
    pick = f"ppo:{AGENTS / 'bc_pick_v1_features' / 'best_model.zip'}"  # Pick-v1's 58 entries
    with pytest.raises(PolicyError, match=r"takes observations of shape \(58,\)"):
        load_policy(ensemble(tmp_path, SEED0, pick, name="pick.yaml"), env)
    # The same model, its run's config saying it learnt on another env config.
    other = tmp_path / "other"
    shutil.copytree(AGENTS / "bc_place_v1_features_seed0", other)
    run = other / "config.yaml"
    run.write_text(
        run.read_text().replace("env_config: {}", "env_config: {task: {lift_height_m: 0.2}}")
    )
    with pytest.raises(PolicyError, match=r"env_config .* members must see the same env"):
        load_policy(
            ensemble(tmp_path, SEED0, f"ppo:{other / 'best_model.zip'}", name="o.yaml"), env
        )
