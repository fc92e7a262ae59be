"""Training: every shipped config trains, saves, reloads and evaluates; resume; bad configs."""

import struct
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from ebvs_gym.train import train as train_module
from ebvs_gym.train.agents import algorithm_class
from ebvs_gym.train.config import load_train_config
from ebvs_gym.train.train import check_config, latest_checkpoint, train, training_returns

from ebvs_gym.config import ConfigError

CONFIGS = sorted(Path(__file__).parents[1].joinpath("configs", "train").glob("*.yaml"))
FAST = ["total_steps=128", "max_episode_steps=24", "n_envs=1", "vec_env=dummy",
        "checkpoint_freq_steps=64", "eval.freq_steps=64", "eval.episodes=1"]  # fmt: skip


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    """Two short expert episodes per (env id, obs mode, observation config) a pretraining
    config reads."""
    from ebvs_gym.train.record import record

    path = tmp_path_factory.mktemp("datasets")
    made: dict[tuple[str, str], str] = {}

    def dataset(cfg) -> tuple[str, str]:
        env_config = cfg.resolved_env_config()
        key = (cfg.env_id, cfg.obs_mode, str(env_config.observation))  # sizes, v1 blocks
        if key not in made:
            name = f"ebvs/test-{len(made)}-v0"
            record("ebvs", cfg.env_id, 2, cfg.obs_mode, name, config=env_config,
                   max_episode_steps=24, data_path=path, progress=False)  # fmt: skip
            made[key] = name
        return made[key], str(path)

    return dataset


def fast_overrides(path: Path, tmp_path: Path, datasets=None) -> list[str]:
    cfg = load_train_config(path)
    on_policy = ["algo_kwargs.n_steps=64", "algo_kwargs.batch_size=32", "algo_kwargs.n_epochs=1"]
    off_policy = ["algo_kwargs.learning_starts=32", "algo_kwargs.buffer_size=1000"]
    small = {"ppo": on_policy, "recurrentppo": on_policy, "sac": off_policy}[cfg.algo]
    if cfg.pretrain is not None:
        name, data_path = datasets(cfg)
        small += [f"pretrain.dataset={name}", "pretrain.extra_datasets=[]",
                  f"pretrain.data_path={data_path}",
                  "pretrain.epochs=2", "pretrain.dagger_episodes=1",
                  f"pretrain.dagger_rounds={min(cfg.pretrain.dagger_rounds, 1)}"]  # fmt: skip
    return [*FAST, *small, f"runs_dir={tmp_path}"]


def test_every_config_is_shipped():
    names = {p.stem for p in CONFIGS}
    assert {"ppo_reach_features", "ppo_reach_surfaces", "recurrent_ppo_pick_features",
            "sac_pick_features", "ppo_reach_state", "ppo_pick_state", "ppo_reach_v1_state",
            "bc_reach_v1_features", "sac_her_reach_v1_state",
            "bc_reach_v1_surfaces"} <= names  # fmt: skip


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_config_trains_saves_reloads_and_evaluates(path, tmp_path, datasets):
    from stable_baselines3.common.evaluation import evaluate_policy

    cfg = load_train_config(path, fast_overrides(path, tmp_path, datasets))
    model = train(cfg, progress=False)
    run = cfg.run_dir
    for name in (
        "config.yaml",
        "final_model.zip",
        "best_model.zip",
        "summary.json",
        "learning_curve.png",
    ):
        assert (run / name).exists(), name
    assert model.num_timesteps >= cfg.total_steps
    assert latest_checkpoint(run) is not None
    assert len(training_returns(run)[0]) >= 1  # the curve's training episodes
    if cfg.obs_mode == "surfaces":
        assert model.observation_space.shape == (3, 48, 64)  # downsampled for the CNN
    if cfg.normalize is not None:  # the statistics travel with every model
        for name in ("best_model", "final_model"):
            assert (run / f"{name}_vecnormalize.npz").exists(), name
    if cfg.pretrain is not None:
        assert (run / "pretrain" / "pretrain.csv").exists()
    envs = train_module.make_envs(cfg, 1, seed=1, vec_env="dummy")
    reloaded = algorithm_class(cfg.algo).load(run / "final_model.zip", env=envs, device="cpu")
    try:
        rewards, lengths = evaluate_policy(
            reloaded, envs, n_eval_episodes=1, return_episode_rewards=True
        )
    finally:
        envs.close()
    assert 1 <= lengths[0] <= 24  # the run's time limit holds for its reloaded envs
    assert np.isfinite(rewards[0])
    if cfg.goal_conditioned or cfg.obs_keys or cfg.residual:  # as the agent saw its envs
        from ebvs_gym.train.evaluate import evaluate

        spec = f"{cfg.algo}:{run / 'final_model.zip'}"
        assert evaluate(spec, cfg.env_id, ["triangle"], 1, max_episode_steps=3, progress=False)


def test_state_training_does_not_simulate_the_event_camera():
    """SB3's make_vec_env asks for rgb_array; a rendering env would sense for nothing."""
    cfg = load_train_config(CONFIGS[0].parent / "ppo_reach_state.yaml")
    envs = train_module.make_envs(cfg, 1, seed=0, vec_env="dummy")
    try:
        assert envs.envs[0].unwrapped.senses is False
    finally:
        envs.close()


def test_resume_reaches_the_same_step_count(tmp_path):
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_features")]
    overrides = fast_overrides(path, tmp_path)
    full = train(load_train_config(path, overrides), progress=False)
    # Interrupt after the first checkpoint: drop what came after it, then resume.
    cfg = load_train_config(path, [*overrides, "name=interrupted"])
    train(cfg.replace(total_steps=64), progress=False)
    assert latest_checkpoint(cfg.run_dir).name == "model_64_steps.zip"
    resumed = train(cfg, resume=True, progress=False)
    assert resumed.num_timesteps == full.num_timesteps == 128


def test_resume_passes_over_a_checkpoint_cut_short(tmp_path):
    """A run stopped while writing its newest checkpoint resumes from the one before (an
    interrupted Tune sweep met a truncated zip and could not resume)."""
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_features")]
    overrides = [*fast_overrides(path, tmp_path), "checkpoint_freq_steps=32", "name=cut"]
    cfg = load_train_config(path, overrides)
    train(cfg.replace(total_steps=64), progress=False)
    newest = latest_checkpoint(cfg.run_dir)
    assert newest.name == "model_64_steps.zip"
    whole = newest.read_bytes()
    with zipfile.ZipFile(newest) as archive:  # cut after its last entry, before the directory
        last = max(archive.infolist(), key=lambda info: info.header_offset)
    name_length, extra_length = struct.unpack_from("<HH", whole, last.header_offset + 26)
    ends = last.header_offset + 30 + name_length + extra_length + last.compress_size
    newest.write_bytes(whole[:ends])
    assert zipfile.is_zipfile(newest)  # the last entry, a .pth, is a zip of its own
    assert latest_checkpoint(cfg.run_dir).name == "model_32_steps.zip"
    newest.write_bytes(whole[:100])  # cut short, as a kill mid-write leaves it
    assert latest_checkpoint(cfg.run_dir).name == "model_32_steps.zip"
    assert train(cfg, resume=True, progress=False).num_timesteps >= 128  # from 32, by rollouts


def test_a_resumed_run_keeps_its_evaluations_and_their_best(tmp_path):
    """The curve and the best model of a run resumed from a checkpoint go on from what was
    evaluated up to the checkpoint (not from nothing: a worse model taken for the best)."""
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_features")]
    overrides = [*fast_overrides(path, tmp_path), "eval.freq_steps=32", "name=interrupted"]
    cfg = load_train_config(path, overrides)
    train(cfg.replace(total_steps=64), progress=False)
    log = cfg.run_dir / "eval" / "evaluations.npz"
    before = np.load(log)
    assert list(before["timesteps"]) == [32, 64]
    envs = train_module.make_envs(cfg, 1, seed=1, vec_env="dummy", training=False)
    try:
        callbacks = train_module.make_callbacks(cfg, envs, time.perf_counter() + 60.0, 32)
        evaluation = callbacks.callbacks[-1]
        assert evaluation.evaluations_timesteps == [32]  # what came after the checkpoint: not
        assert evaluation.best_mean_reward == pytest.approx(before["results"][0].mean())
    finally:
        envs.close()
    train(cfg, resume=True, progress=False)
    after = np.load(log)
    assert list(after["timesteps"]) == [32, 64, 96, 128]
    np.testing.assert_array_equal(after["results"][:2], before["results"])
    np.testing.assert_array_equal(after["successes"][:2], before["successes"])


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["algo=ppg"], "unknown algorithm 'ppg'"),
        (["learning_rate=0.1"], "unknown key.*learning_rate"),
        (["algo_kwargs.n_stepz=8"], r"\['n_stepz'\] are not arguments of PPO"),
        (["policy=CnnPolicy"], "cannot take obs_mode='features'"),
        (
            [
                "obs_mode=surfaces",
                "policy=CnnPolicy",
                "algo=sac",
                "algo_kwargs={buffer_size: 100000000}",
            ],
            "replay buffer needs",
        ),
        (["env_config={task: {lift_heigth_m: 1}}"], "lift_heigth_m"),
        (["env_preset=sunny"], "neither a YAML file nor a preset"),
        (["shape=circle"], "shape 'circle' is not one of triangle"),
        (["total_steps"], "must be key=value"),
        (["obs_keys=[surfaces]"], "picks entries of a 'dict' observation"),
        (
            ["obs_mode=dict", "policy=MultiInputPolicy", "obs_keys=[proprioception]"],
            r"\['proprioception'\] are not entries of ebvs_gym/EBVSReach-v0's dict",
        ),
        (["obs_mode=dict", "policy=MultiInputPolicy", "obs_keys=[pixels]"], "is not one of"),
    ],
)
def test_bad_configs_fail_before_any_env_is_built(overrides, message, monkeypatch):
    def no_envs(*args, **kwargs):
        raise AssertionError("an env was built")

    monkeypatch.setattr(train_module, "make_envs", no_envs)
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_features")]
    with pytest.raises(ConfigError, match=message):
        cfg = load_train_config(path, overrides)
        check_config(cfg)
        train(cfg, progress=False)


def test_overrides_may_follow_resume_on_the_command_line(capsys):
    """`ebvs-train CONFIG --resume key=value` parses; the unknown key is then the error."""
    with pytest.raises(SystemExit):
        train_module.main([str(CONFIGS[0]), "--resume", "no_such_key=1"])
    err = capsys.readouterr().err
    assert "unrecognized arguments" not in err and "no_such_key" in err


def test_env_config_is_laid_over_the_preset():
    """Every shipped config learns on its preset's rewards (v0: learning; v1: the id's own or
    the staged scheme it names) laid over the id's defaults; its own keys win."""
    from ebvs_gym.envs import load_env_config

    learning = load_env_config("learning").task
    assert learning.failure_penalty > load_env_config(None).task.failure_penalty
    v1 = load_env_config(None, base="v1")
    staged = load_env_config("staged", base="v1")
    assert (staged.task.reward_scheme, v1.task.reward_scheme) == ("staged", "cost")
    assert staged.observation == v1.observation and staged.action == v1.action
    for path in CONFIGS:
        cfg = load_train_config(path)
        if "PickAndPlace" in cfg.env_id:  # v1 and the place preset under it
            expected = load_env_config(cfg.env_preset, base=("v1", "place")).task
            scheme = "staged" if cfg.env_preset == "staged_place" else "cost"
            assert expected.reward_scheme == scheme, path.stem
        elif cfg.env_id.endswith("-v1"):
            expected = staged.task if cfg.env_preset == "staged" else v1.task
        else:
            expected = learning
        own = cfg.env_config.get("task", {})  # e.g. the residual's grasp term
        assert cfg.resolved_env_config().task == expected.merged(own), path.stem
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_surfaces")]
    cfg = load_train_config(path, ["env_config.task.failure_penalty=7"])
    resolved = cfg.resolved_env_config()
    assert resolved.observation.surface_size == (64, 48)
    assert resolved.task.failure_penalty == 7 and resolved.task.distance_weight == 0.1


def test_a_run_shorter_than_the_evaluation_interval_still_has_a_best_model(tmp_path):
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_v1_state")]
    overrides = [*fast_overrides(path, tmp_path), "total_steps=64", "eval.freq_steps=100000"]
    cfg = load_train_config(path, overrides)
    train(cfg, progress=False)
    evaluations = np.load(cfg.run_dir / "eval" / "evaluations.npz")
    assert list(evaluations["timesteps"]) == [64]  # the one evaluation, at the end
    assert (cfg.run_dir / "best_model.zip").exists()
    assert (cfg.run_dir / "learning_curve.png").exists()


def test_subprocess_training_envs_with_an_in_process_evaluation_env_do_not_warn(tmp_path):
    import warnings

    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_state")]
    overrides = [*fast_overrides(path, tmp_path), "n_envs=2", "vec_env=subproc"]
    cfg = load_train_config(path, overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        train(cfg, progress=False)
    assert cfg.normalize is None  # no VecNormalize around both, which would hide the classes
    assert not [w for w in caught if train_module.EVAL_ENV_TYPE_WARNING in str(w.message)]


def test_evaluation_sees_what_training_saw_through_the_saved_normalisation(tmp_path):
    import gymnasium as gym
    from ebvs_gym.train.agents import NormalizedPolicy, load_policy

    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_v1_state")]
    cfg = load_train_config(path, fast_overrides(path, tmp_path))
    model = train(cfg, progress=False)
    env = gym.make(cfg.env_id, obs_mode=cfg.obs_mode)
    policy = load_policy(f"ppo:{cfg.run_dir / 'final_model.zip'}", env)
    assert isinstance(policy, NormalizedPolicy)
    obs, _ = env.reset(seed=0)
    normalizer = model.get_vec_normalize_env()
    expected, _ = model.predict(normalizer.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(policy.predict(obs, deterministic=True)[0], expected, atol=1e-6)
    raw, _ = model.predict(obs, deterministic=True)
    assert not np.allclose(raw, expected)  # without the statistics the agent acts otherwise
    env.close()


def test_a_run_folder_holds_one_run(tmp_path):
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_v1_state")]
    cfg = load_train_config(path, [*fast_overrides(path, tmp_path), "total_steps=64"])
    with pytest.raises(ConfigError, match="no checkpoint"):  # before any env is built
        train(cfg, resume=True, progress=False)
    train(cfg, progress=False)
    with pytest.raises(ConfigError, match="holds a run already: --resume"):
        train(cfg, progress=False)
    (cfg.run_dir / "stale.txt").write_text("from the earlier run")
    train(cfg, progress=False, overwrite=True)
    assert not (cfg.run_dir / "stale.txt").exists() and (cfg.run_dir / "best_model.zip").exists()


def test_ebvs_eval_builds_the_env_the_agent_learned_on(tmp_path):
    """A surfaces agent saw 64 x 48 surfaces: its run's env config comes with it."""
    from ebvs_gym.train.evaluate import evaluate

    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_surfaces")]
    cfg = load_train_config(path, [*fast_overrides(path, tmp_path), "total_steps=64"])
    train(cfg, progress=False)
    spec = f"ppo:{cfg.run_dir / 'final_model.zip'}"
    results = evaluate(spec, cfg.env_id, ["triangle"], 1, max_episode_steps=3, progress=False)
    assert results[0].steps == 3


def test_the_budget_leaves_room_for_the_final_evaluation(tmp_path):
    """Training stops once what is left of the budget is shorter than the longest evaluation
    so far, so that the final one does not run past it."""

    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_v1_state")]
    cfg = load_train_config(path, [*fast_overrides(path, tmp_path), "budget_minutes=10"])
    eval_envs = train_module.make_envs(cfg, 1, seed=0, vec_env="dummy", training=False)
    try:
        callbacks = train_module.make_callbacks(cfg, eval_envs, time.perf_counter() + 60.0)
        stop, evaluation = callbacks.callbacks[0], callbacks.callbacks[-1]
        assert stop._on_step()  # a minute left, no evaluation yet
        evaluation.longest_s = 30.0
        assert stop._on_step()
        evaluation.longest_s = 90.0  # one more would end past the budget
        assert not stop._on_step()
    finally:
        eval_envs.close()


def test_a_wall_clock_budget_stops_training_and_still_evaluates(tmp_path):
    path = CONFIGS[[p.stem for p in CONFIGS].index("ppo_reach_v1_state")]
    overrides = [*fast_overrides(path, tmp_path), "total_steps=10000000", "budget_minutes=0.1"]
    cfg = load_train_config(path, overrides)
    model = train(cfg, progress=False)
    assert 0 < model.num_timesteps < 10_000_000
    evaluations = np.load(cfg.run_dir / "eval" / "evaluations.npz")
    assert evaluations["timesteps"][-1] == model.num_timesteps  # the evaluation at the end
