"""Model files load without running code: normalisation as plain arrays, SB3 zips rebuilt, an
old pickle only when trusted (docs/trust.md)."""

import base64
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from ebvs_gym.train import artifacts
from ebvs_gym.train.agents import (
    FrameStackedPolicy,
    NormalizedPolicy,
    PolicyError,
    algorithm_class,
    load_policy,
    run_agent_view,
    run_env_config,
    saved_algorithm,
)
from ebvs_gym.train.artifacts import (
    UntrustedFileError,
    convert,
    legacy_normalizer_path,
    load_model,
    load_normalization,
    normalizer_path,
    save_normalization,
)
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

REPO = Path(__file__).parents[1]
AGENTS = REPO / "docs" / "agents"
STATE_AGENT = AGENTS / "ppo_reach_v1_state"  # PPO on a Box, normalised: the fastest env


class Exploit:
    """What a hostile pickle does: here, create a file when it is unpickled."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


class ToyEnv(gym.Env):
    """A Box or Dict observation (with a uint8 image entry left unnormalised, as ebvs-train
    leaves surfaces), for VecNormalize alone."""

    def __init__(self, dict_obs: bool):
        box = spaces.Box(-5.0, 5.0, (4,), np.float32)
        image = spaces.Box(0, 255, (3, 8, 8), np.uint8)
        self.observation_space = (
            spaces.Dict({"state": box, "goal": spaces.Box(-1, 1, (2,)), "image": image})
            if dict_obs
            else box
        )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), float(self.np_random.normal()), False, False, {}


def trained_vec_normalize(dict_obs: bool, norm_obs: bool = True, steps: int = 50):
    keys = ["state", "goal"] if dict_obs else None
    envs = DummyVecEnv([lambda: ToyEnv(dict_obs)] * 2)
    envs.seed(0)
    envs.observation_space.seed(0)
    envs.action_space.seed(0)
    vec = VecNormalize(envs, norm_obs=norm_obs, norm_obs_keys=keys, clip_obs=3.0, gamma=0.9)
    vec.reset()
    for _ in range(steps):
        vec.step(np.stack([envs.action_space.sample() for _ in range(2)]))
    return vec


def observations(space: gym.Space, n: int = 32):
    space.seed(1)
    batch = [space.sample() for _ in range(n)]
    if isinstance(space, spaces.Dict):
        return {k: np.stack([b[k] for b in batch]) * (3 if k != "image" else 1) for k in space}
    return np.stack(batch) * 3  # beyond the clip too


def assert_same_normalized(ours, theirs):
    if isinstance(theirs, dict):
        assert list(ours) == list(theirs)
        for key in theirs:
            assert ours[key].dtype == theirs[key].dtype
            assert ours[key].tobytes() == theirs[key].tobytes(), key
    else:
        assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()


@pytest.mark.parametrize(
    ("dict_obs", "norm_obs"), [(False, True), (True, True), (False, False)], ids=str
)
def test_the_npz_round_trip_normalizes_exactly_as_vecnormalize(tmp_path, dict_obs, norm_obs):
    vec = trained_vec_normalize(dict_obs, norm_obs)
    path = save_normalization(vec, tmp_path / "best_model_vecnormalize.npz")
    with np.load(path, allow_pickle=False) as archive:  # plain arrays only
        assert all(archive[name].dtype != object for name in archive.files)
    obs = observations(vec.observation_space)
    for loaded in (load_normalization(path), load_normalization(path, vec.venv)):
        assert_same_normalized(loaded.normalize_obs(obs), vec.normalize_obs(obs))
        for name in ("clip_obs", "clip_reward", "gamma", "epsilon", "norm_obs", "norm_reward"):
            assert getattr(loaded, name) == getattr(vec, name), name
        assert loaded.norm_obs_keys == vec.norm_obs_keys
        assert loaded.ret_rms.var.tobytes() == vec.ret_rms.var.tobytes()
        assert loaded.ret_rms.count == vec.ret_rms.count
        rewards = np.linspace(-3, 3, 7)
        assert loaded.normalize_reward(rewards).tobytes() == vec.normalize_reward(rewards).tobytes()
    if norm_obs:  # the statistics were learnt, not the defaults
        assert not np.array_equal(vec.normalize_obs(obs)["state" if dict_obs else ...], obs)


def test_a_file_that_is_not_statistics_is_named(tmp_path):
    np.savez(tmp_path / "x.npz", mean=np.zeros(3))
    with pytest.raises(ValueError, match=r"x\.npz holds no VecNormalize statistics"):
        load_normalization(tmp_path / "x.npz")


def test_normalizer_paths_sit_beside_their_models():
    assert normalizer_path(Path("r/best_model.zip")) == Path("r/best_model_vecnormalize.npz")
    checkpoint = Path("r/checkpoints/model_64_steps.zip")
    assert normalizer_path(checkpoint).name == "model_vecnormalize_64_steps.npz"
    assert legacy_normalizer_path(checkpoint).name == "model_vecnormalize_64_steps.pkl"


@pytest.fixture
def agent(tmp_path):
    """A copy of a committed agent's folder (zip, config.yaml, statistics)."""
    return Path(shutil.copytree(STATE_AGENT, tmp_path / "agent"))


@pytest.fixture
def reach_v1(make_env):
    return make_env("ebvs_gym/EBVSReach-v1", obs_mode="state")


class SpaceEnv(ToyEnv):
    """An env of given spaces, to wrap statistics in envs as training does."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space):
        self.observation_space, self.action_space = observation_space, action_space


def make_legacy(folder: Path, env: gym.Env) -> VecNormalize:
    """SB3's own pickle of the statistics beside a model (``VecNormalize.save``, as ebvs-train
    wrote them before), in place of the plain file."""
    plain = folder / "best_model_vecnormalize.npz"
    venv = DummyVecEnv([lambda: SpaceEnv(env.observation_space, env.action_space)])
    vec = load_normalization(plain, venv)
    vec.save(str(folder / "best_model_vecnormalize.pkl"))
    plain.unlink()
    return vec


def test_a_crafted_pickle_beside_a_zip_is_refused_and_never_run(agent, reach_v1, tmp_path):
    marker = tmp_path / "pwned"
    (agent / "best_model_vecnormalize.npz").unlink()
    (agent / "best_model_vecnormalize.pkl").write_bytes(pickle.dumps(Exploit(marker)))
    spec = f"ppo:{agent / 'best_model.zip'}"
    with pytest.raises(PolicyError, match=r"best_model_vecnormalize\.pkl loads only by unpickling"):
        load_policy(spec, reach_v1)
    assert not marker.exists()
    with pytest.raises(UntrustedFileError):  # the converter refuses it as well, unread
        convert([agent])
    assert not marker.exists()
    load_policy(spec, reach_v1, trust_pickle=True)  # what the flag means: it runs
    assert marker.exists()


def program_args(program: str, agent: Path, out: Path) -> tuple:
    """(main, its arguments for one short episode of ``agent``) for each program."""
    from ebvs_gym.train import compare, evaluate, record

    policy = ["--policy", f"ppo:{agent / 'best_model.zip'}", "--env", "ebvs_gym/EBVSReach-v1"]
    short = ["--shape", "triangle", "--episodes", "1", "--max-episode-steps", "3"]
    if program == "ebvs-record":
        extra = ["--obs-mode", "state", "--out", "pickled", "--data-path", str(out)]
        return record.main, [*policy, *short, *extra]
    return {"ebvs-eval": evaluate.main, "ebvs-compare": compare.main}[program], [
        *policy, *short, "--out", str(out)]  # fmt: skip


PROGRAMS = ["ebvs-eval", "ebvs-compare", "ebvs-record"]


@pytest.mark.parametrize("program", PROGRAMS)
def test_the_programs_refuse_a_pickle_in_one_line_and_exit_2(program, agent, tmp_path, capsys):
    marker = tmp_path / "pwned"
    (agent / "best_model_vecnormalize.npz").unlink()
    (agent / "best_model_vecnormalize.pkl").write_bytes(pickle.dumps(Exploit(marker)))
    main, args = program_args(program, agent, tmp_path / "out")
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert "runs any code" in lines[-1] and "--trust-pickle" in lines[-1]
    assert not lines[-1].startswith(" ") and "Traceback" not in "".join(lines)
    assert not marker.exists()
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())


@pytest.mark.parametrize("program", PROGRAMS)
def test_the_programs_load_an_old_pickle_with_the_flag(program, agent, reach_v1, tmp_path):
    main, args = program_args(program, agent, tmp_path / "plain")
    assert main(args) == 0
    make_legacy(agent, reach_v1)
    main, args = program_args(program, agent, tmp_path / "pickled")
    assert main([*args, "--trust-pickle"]) == 0
    if program == "ebvs-eval":  # the same records as from the plain statistics
        plain, pickled = (json.loads((tmp_path / f / "episodes.json").read_text())
                          for f in ("plain", "pickled"))  # fmt: skip
        for episode in (*plain, *pickled):
            episode.pop("wall_s")
        assert plain == pickled


def test_an_old_pickle_loads_with_the_flag_and_normalizes_as_the_plain_file(agent, reach_v1):
    plain = load_normalization(agent / "best_model_vecnormalize.npz")
    make_legacy(agent, reach_v1)
    spec = f"ppo:{agent / 'best_model.zip'}"
    with pytest.raises(PolicyError, match="--trust-pickle"):
        load_policy(spec, reach_v1)
    policy = load_policy(spec, reach_v1, trust_pickle=True)
    assert isinstance(policy, NormalizedPolicy)
    obs = observations(reach_v1.observation_space)
    assert_same_normalized(policy.normalizer.normalize_obs(obs), plain.normalize_obs(obs))


def test_convert_writes_the_plain_file_that_normalizes_to_the_bit(agent, reach_v1, capsys):
    legacy = make_legacy(agent, reach_v1)
    checkpoints = agent / "checkpoints"
    checkpoints.mkdir()
    with open(checkpoints / "model_vecnormalize_64_steps.pkl", "wb") as file:
        pickle.dump(legacy, file)
    with pytest.raises(SystemExit) as exit_:  # the command line: exit 2 without the flag
        artifacts.main(["convert", str(agent)])
    assert exit_.value.code == 2 and "--trust-pickle" in capsys.readouterr().err
    assert artifacts.main(["convert", str(agent), "--trust-pickle"]) == 0
    assert not list(agent.rglob("*.pkl"))
    assert (checkpoints / "model_vecnormalize_64_steps.npz").exists()
    obs = observations(reach_v1.observation_space)
    converted = load_normalization(agent / "best_model_vecnormalize.npz")
    assert_same_normalized(converted.normalize_obs(obs), legacy.normalize_obs(obs))
    policy = load_policy(f"ppo:{agent / 'best_model.zip'}", reach_v1)  # no flag needed now
    assert isinstance(policy, NormalizedPolicy)


def test_no_committed_agent_needs_a_pickle():
    assert not list(AGENTS.rglob("*.pkl"))
    assert sorted(p.parent.name for p in AGENTS.rglob("*_vecnormalize.npz")) == sorted(
        p.parent.name
        for p in AGENTS.glob("*/config.yaml")
        if yaml.safe_load(p.read_text()).get("normalize") is not None
    )


def rewrite_zip(source: Path, target: Path, change) -> None:
    """A copy of an SB3 zip with its JSON ``data`` changed by ``change(data)``."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for item in old.infolist():
            content = old.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                change(data)
                content = json.dumps(data).encode()
            new.writestr(item, content)


def hostile(marker: Path) -> str:
    return base64.b64encode(pickle.dumps(Exploit(marker))).decode()


def test_a_zip_loads_without_unpickling_any_entry(agent, reach_v1, tmp_path):
    """Every pickled entry SB3 would unpickle swapped for one that creates a file: the agent
    loads, acts as before, and the file is never made."""
    marker = tmp_path / "pwned"
    original = agent / "original.zip"
    (agent / "best_model.zip").rename(original)

    def poison(data):
        for key in artifacts.pickled_entries(data):
            data[key][":serialized:"] = hostile(marker)

    rewrite_zip(original, agent / "best_model.zip", poison)
    spec = f"ppo:{agent / 'best_model.zip'}"
    assert saved_algorithm(agent / "best_model.zip").__name__ == "PPO"
    policy = load_policy(spec, reach_v1)
    assert not marker.exists()
    trusted = algorithm_class("ppo").load(original, device="cpu")  # SB3's own load
    obs = observations(reach_v1.observation_space)
    normalized = policy.normalizer.normalize_obs(obs)
    ours, _ = policy.model.predict(normalized, deterministic=True)
    theirs, _ = trusted.predict(normalized, deterministic=True)
    assert ours.tobytes() == theirs.tobytes()


def test_a_zip_entry_that_cannot_be_rebuilt_is_refused_and_never_run(agent, reach_v1, tmp_path):
    marker = tmp_path / "pwned"
    original = agent / "original.zip"
    (agent / "best_model.zip").rename(original)

    def add_unknown(data):
        data["mystery"] = {":type:": "<class 'x.Y'>", ":serialized:": hostile(marker)}

    rewrite_zip(original, agent / "best_model.zip", add_unknown)
    with pytest.raises(PolicyError, match=r"best_model\.zip's mystery .*--trust-pickle"):
        load_policy(f"ppo:{agent / 'best_model.zip'}", reach_v1)
    assert not marker.exists()


def test_a_zip_of_other_observations_is_refused_with_their_shapes(agent, make_env):
    features = make_env("ebvs_gym/EBVSReach-v1", obs_mode="features")
    with pytest.raises(PolicyError, match=r"takes observations of shape \(24,\) but"):
        load_policy(f"ppo:{agent / 'best_model.zip'}", features)


# One of each kind: PPO on a Box, on a Dict with surfaces, with a frame stack; SAC with HER.
KINDS = ["ppo_reach_v1_state", "bc_reach_v1_surfaces", "bc_reach_v1_features_stack4",
         "sac_her_reach_v1_state"]  # fmt: skip


@pytest.mark.parametrize("name", KINDS)
def test_a_committed_agent_acts_as_sb3s_own_load_of_it(name, monkeypatch):
    folder = AGENTS / name
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    env = gym.make(cfg["env_id"], obs_mode=cfg["obs_mode"], config=run_env_config(
        f"{cfg['algo']}:{folder / 'best_model.zip'}"))  # fmt: skip
    spec = f"{cfg['algo']}:{folder / 'best_model.zip'}"
    view = run_agent_view(spec, env)

    def refuse(*_args, **_kwargs):
        raise AssertionError("something was unpickled")

    with monkeypatch.context() as patch:
        patch.setattr(pickle, "loads", refuse)
        patch.setattr(pickle, "load", refuse)
        patch.setattr("cloudpickle.loads", refuse)
        policy = load_policy(spec, view)
    model = policy.policy if isinstance(policy, FrameStackedPolicy) else policy
    model = model.model if isinstance(model, NormalizedPolicy) else model
    inference = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}
    trusted = algorithm_class(cfg["algo"]).load(
        folder / "best_model.zip", device="cpu", custom_objects=inference
    )
    assert str(model.observation_space) == str(trusted.observation_space)
    assert model.policy_kwargs == trusted.policy_kwargs
    obs = observations(trusted.observation_space, 16)
    ours, _ = model.predict(obs, deterministic=True)
    theirs, _ = trusted.predict(obs, deterministic=True)
    assert ours.tobytes() == theirs.tobytes()
    view.close()


@pytest.mark.parametrize("name", ["a2c", "ppo", "trpo", "recurrentppo", "sac", "td3"])
def test_every_algorithm_the_configs_use_loads_unpickled_and_acts_as_saved(name, tmp_path):
    import inspect

    algo = algorithm_class(name)
    env = gym.make("Pendulum-v1")
    small = {"buffer_size": 10} if "buffer_size" in inspect.signature(algo).parameters else {}
    policy = "MlpLstmPolicy" if name == "recurrentppo" else "MlpPolicy"
    algo(policy, env, device="cpu", seed=0, **small).save(tmp_path / "model.zip")
    no_buffer = {"replay_buffer_class": None, "replay_buffer_kwargs": {}} if small else None
    safe = load_model(algo, tmp_path / "model.zip", env.observation_space, env.action_space,
                      custom_objects=no_buffer)  # fmt: skip
    trusted = algo.load(tmp_path / "model.zip", device="cpu", custom_objects=no_buffer)
    obs = observations(env.observation_space, 16)
    assert safe.predict(obs, deterministic=True)[0].tobytes() == (
        trusted.predict(obs, deterministic=True)[0].tobytes()
    )


def test_load_model_refuses_a_space_other_than_the_envs(agent, tmp_path):
    other = spaces.Box(-1.0, 1.0, (24,), np.float32)  # the shape, not the bounds, of its own
    with pytest.raises(UntrustedFileError, match="observation_space"):
        load_model(algorithm_class("ppo"), agent / "best_model.zip", other, other)


def test_training_saves_the_plain_format(tmp_path):
    from ebvs_gym.train import train as train_module
    from ebvs_gym.train.config import load_train_config

    path = REPO / "configs" / "train" / "ppo_reach_v1_state.yaml"
    fast = ["total_steps=128", "max_episode_steps=24", "n_envs=1", "vec_env=dummy",
            "checkpoint_freq_steps=64", "eval.freq_steps=64", "eval.episodes=1",
            "algo_kwargs.n_steps=64", "algo_kwargs.batch_size=32", "algo_kwargs.n_epochs=1",
            f"runs_dir={tmp_path}"]  # fmt: skip
    cfg = load_train_config(path, fast)
    assert cfg.normalize is not None
    model = train_module.train(cfg, progress=False)
    run = cfg.run_dir
    assert not [p for p in run.rglob("*.pkl") if "vecnormalize" in p.name]
    plain = ["best_model_vecnormalize.npz", "final_model_vecnormalize.npz",
             "checkpoints/model_vecnormalize_64_steps.npz"]  # fmt: skip
    assert all((run / name).exists() for name in plain), plain
    saved = load_normalization(run / "final_model_vecnormalize.npz")
    vec = model.get_vec_normalize_env()
    obs = observations(vec.observation_space)
    assert_same_normalized(saved.normalize_obs(obs), vec.normalize_obs(obs))
    # --resume reads them back into the training envs
    envs = train_module.make_envs(cfg, 1, seed=1, vec_env="dummy")
    checkpoint = run / "checkpoints" / "model_64_steps.zip"
    try:
        resumed = train_module.resumed_normalization(checkpoint, envs)
        ours = load_normalization(normalizer_path(checkpoint))
        assert_same_normalized(resumed.normalize_obs(obs), ours.normalize_obs(obs))
        assert resumed.venv is envs.venv and resumed.training
    finally:
        envs.close()
