"""``ebvs-train CONFIG.yaml [key=value ...]``: train an SB3 agent on an EBVS task.

Reads top to bottom (CleanRL's habit): the configuration is checked before any env is built,
then the vector envs, the algorithm, the callbacks (checkpoints, evaluation on fixed seeds),
the loop, and the learning curve. Everything goes to ``runs/NAME/``::

    runs/NAME/config.yaml        the resolved configuration
    runs/NAME/tb/                TensorBoard logs
    runs/NAME/checkpoints/       a checkpoint every checkpoint_freq_steps (and replay buffer)
    runs/NAME/eval/              evaluations.npz (success rate, grasp error per evaluation)
    runs/NAME/best_model.zip     the best evaluated model
    runs/NAME/final_model.zip    the model at the end
    runs/NAME/*_vecnormalize.npz the normalisation statistics of each model (with `normalize`),
                                 plain arrays (ebvs_gym.train.artifacts; no pickle)
    runs/NAME/pretrain*          behaviour cloning's losses and curve (with `pretrain`)
    runs/NAME/learning_curve.png
    runs/NAME/summary.json       steps trained, wall time

``--resume`` continues from the newest checkpoint: no more than one checkpoint interval of
work is lost.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import re
import shutil
import time
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from ebvs_gym.train.agents import algorithm_class
from ebvs_gym.train.artifacts import (
    legacy_normalizer_path,
    load_normalization,
    normalizer_path,
    save_normalization,
)
from ebvs_gym.train.cli import OneLineParser, train_config_help
from ebvs_gym.train.config import TrainConfig, load_train_config

from ebvs_gym.cli import unwritable
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.base import make_observation_space
from ebvs_gym.envs.config import OBS_MODES

__all__ = ["build_model", "check_config", "main", "train"]

ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")
# The SB3 policy family each obs mode needs (a "surfaces" agent may also be MultiInput).
POLICY_FOR_OBS_MODE = {"surfaces": "Cnn", "dict": "MultiInput", "features": "Mlp", "state": "Mlp"}
assert set(POLICY_FOR_OBS_MODE) == set(OBS_MODES), "every obs mode needs its policy family"
EVAL_ENV_TYPE_WARNING = "Training and eval env are not of the same type"
MEMORY_FRACTION = 0.8  # a replay buffer may take this share of the machine's memory


# -- 1. the configuration, checked before any env is built ---------------------------------------
def resolve_policy_kwargs(policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    """Turn names in YAML into the objects SB3 wants (no strings passed to eval)."""
    import torch.nn as nn

    kwargs = dict(policy_kwargs)
    if "activation_fn" in kwargs:
        name = kwargs["activation_fn"]
        if name not in ACTIVATIONS:
            raise ConfigError(
                f"policy_kwargs.activation_fn={name!r} is not one of {', '.join(ACTIVATIONS)}"
            )
        classes = {
            "tanh": nn.Tanh,
            "relu": nn.ReLU,
            "elu": nn.ELU,
            "leaky_relu": nn.LeakyReLU,
            "gelu": nn.GELU,
            "silu": nn.SiLU,
        }
        kwargs["activation_fn"] = classes[name]
    return kwargs


def resolve_algo_kwargs(algo_kwargs: dict[str, Any]) -> dict[str, Any]:
    """Turn a replay buffer's name in YAML into its class (only SB3's own are known)."""
    kwargs = dict(algo_kwargs)
    name = kwargs.get("replay_buffer_class")
    if name is not None:
        from stable_baselines3 import HerReplayBuffer
        from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer

        known = {c.__name__: c for c in (HerReplayBuffer, DictReplayBuffer, ReplayBuffer)}
        if name not in known:
            raise ConfigError(
                f"algo_kwargs.replay_buffer_class={name!r} is not one of {', '.join(known)}"
            )
        kwargs["replay_buffer_class"] = known[name]
    return kwargs


def _replay_buffer_bytes(cfg: TrainConfig, algo: type) -> int:
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    if not issubclass(algo, OffPolicyAlgorithm):
        return 0
    space = make_observation_space(cfg.resolved_env_config(), cfg.obs_mode)
    boxes = space.spaces.values() if hasattr(space, "spaces") else [space]
    obs_bytes = sum(int(np.prod(b.shape)) * b.dtype.itemsize for b in boxes) * cfg.frame_stack
    default = inspect.signature(algo.__init__).parameters["buffer_size"].default
    size = int(cfg.algo_kwargs.get("buffer_size", default))
    copies = 1 if cfg.algo_kwargs.get("optimize_memory_usage") else 2  # obs and next_obs
    return size * (copies * obs_bytes + 64)


def check_config(cfg: TrainConfig) -> type:
    """Everything that can be checked without an env; returns the algorithm class.

    Raises:
        ConfigError: unknown algorithm or keyword, a policy that cannot take the obs mode, a
            replay buffer that cannot fit in memory, a bad env config.
    """
    try:
        algo = algorithm_class(cfg.algo)
    except ValueError as exc:
        raise ConfigError(f"algo: {exc}") from None
    params = inspect.signature(algo.__init__).parameters
    unknown = sorted(set(cfg.algo_kwargs) - set(params) - {"policy", "env"})
    if unknown:
        raise ConfigError(f"algo_kwargs {unknown} are not arguments of {algo.__name__}")
    image = cfg.obs_mode == "surfaces"
    needs = POLICY_FOR_OBS_MODE[cfg.obs_mode]
    if cfg.goal_conditioned:
        needs = "MultiInput"
    if not cfg.policy.startswith(needs) and not (image and cfg.policy.startswith("Cnn")):
        raise ConfigError(
            f"policy {cfg.policy!r} cannot take obs_mode={cfg.obs_mode!r}: use a {needs}... policy "
            f"(e.g. {needs}Policy{', or MultiInputPolicy with obs_mode dict' if image else ''})"
        )
    env_config = cfg.resolved_env_config()
    if cfg.obs_keys is not None:
        entries = make_observation_space(env_config, "dict").spaces
        missing = sorted(set(cfg.obs_keys) - set(entries))
        if missing:
            raise ConfigError(
                f"obs_keys {missing} are not entries of {cfg.env_id}'s dict observation "
                f"({', '.join(entries)}); 'proprioception' needs "
                "env_config.observation.proprioception: true (on in v1)"
            )
    resolve_policy_kwargs(cfg.policy_kwargs)
    resolve_algo_kwargs(cfg.algo_kwargs)
    needed = _replay_buffer_bytes(cfg, algo)
    available = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") * MEMORY_FRACTION
    if needed > available:
        raise ConfigError(
            f"the replay buffer needs {needed / 2**30:.1f} GiB but {available / 2**30:.1f} GiB "
            "may be used: lower algo_kwargs.buffer_size or downsample "
            "env_config.observation.surface_size"
        )
    return algo


# -- 2. the environments ----------------------------------------------------------------------
def make_envs(cfg: TrainConfig, n_envs: int, seed: int, vec_env: str, training: bool = True):
    """SB3's make_vec_env with Monitor recording success, frame stacking and normalisation.

    Evaluation envs (``training=False``) normalise observations with the statistics the
    training envs learn (SB3's EvalCallback copies them before each evaluation), not rewards.
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecFrameStack

    vec_cls = SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv
    env_id, env_kwargs = env_arguments(cfg)
    envs = make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=vec_cls,
        env_kwargs=env_kwargs,
        monitor_kwargs={"info_keywords": ("is_success",)},
        wrapper_class=cfg.agent_view,
    )
    if cfg.frame_stack > 1:
        envs = VecFrameStack(envs, cfg.frame_stack)
    return normalized(envs, cfg, training)


def env_arguments(cfg: TrainConfig) -> tuple[str, dict[str, Any]]:
    """The id and keyword arguments of ``gym.make`` for one training env."""
    env_kwargs = {
        "shape": cfg.shape,
        "obs_mode": cfg.obs_mode,
        "reward_mode": cfg.reward_mode,
        "config": cfg.resolved_env_config(),
        # make_vec_env asks for rgb_array by default, and a rendering env must simulate the
        # event camera even for "state" observations: training never renders.
        "render_mode": None,
    }
    if cfg.max_episode_steps is not None:
        env_kwargs["max_episode_steps"] = cfg.max_episode_steps
    # Workers start fresh (forkserver): "module:id" makes gym.make import the package there.
    return (cfg.env_id if ":" in cfg.env_id else f"ebvs_gym:{cfg.env_id}"), env_kwargs


def pretrain(cfg: TrainConfig, model, progress: bool) -> None:
    """Behaviour cloning (and DAgger rounds) of ``model``'s policy before any RL."""
    import gymnasium as gym
    from ebvs_gym.train.pretrain import behaviour_clone, dagger

    normalizer = model.get_vec_normalize_env()  # None without cfg.normalize
    log_dir = cfg.run_dir / "pretrain"
    if cfg.pretrain.dagger_rounds:
        env_id, env_kwargs = env_arguments(cfg)
        summary = dagger(
            model,
            cfg.pretrain,
            lambda: gym.make(env_id, **env_kwargs),
            log_dir,
            vec_normalize=normalizer,
            progress=progress,
        )
        for r in summary["rounds"]:
            print(f"DAgger round {r['round']}: the student succeeded in {r['success_rate']:.0%}")
    else:
        summary = behaviour_clone(model, cfg.pretrain, log_dir, normalizer, progress)
    (log_dir / "summary.json").write_text(json.dumps(summary, indent=2))


def evaluate_now(callbacks) -> None:
    """One evaluation at the end through SB3's own EvalCallback (its log, its best model),
    unless its last one was at this step: every finished run has a best model and a curve."""
    from stable_baselines3.common.callbacks import EvalCallback

    callback = next(c for c in callbacks.callbacks if isinstance(c, EvalCallback))
    done = callback.evaluations_timesteps
    if done and done[-1] == callback.model.num_timesteps:
        return
    callback.n_calls, callback.eval_freq = 0, 1  # on_step counts this call: 1 % 1 == 0
    callback.on_step()


def normalized(envs, cfg: TrainConfig, training: bool):
    """``envs`` in SB3's VecNormalize as ``cfg.normalize`` asks (images are left as they are)."""
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecNormalize

    norm = cfg.normalize
    if norm is None:
        return envs
    space = envs.observation_space
    keys = (
        [k for k, b in space.spaces.items() if b.dtype != np.uint8]
        if isinstance(space, spaces.Dict)
        else None
    )
    observations = norm.observations and space.dtype != np.uint8 if keys is None else bool(keys)
    return VecNormalize(
        envs,
        training=training,
        norm_obs=observations,
        norm_reward=norm.rewards and training,
        norm_obs_keys=keys,
        clip_obs=norm.clip_obs,
        gamma=float(cfg.algo_kwargs.get("gamma", 0.99)),
    )


# -- 3. the algorithm --------------------------------------------------------------------------
def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest whole ``checkpoints/model_N_steps.zip`` of a run: one cut short (the run
    stopped while writing it) is passed over for the one before."""
    found = sorted(
        (int(m.group(1)), p)
        for p in (run_dir / "checkpoints").glob("model_*_steps.zip")
        if (m := re.search(r"_(\d+)_steps", p.name))
    )
    return next((p for _, p in reversed(found) if _whole_model_zip(p)), None)


def _whole_model_zip(path: Path) -> bool:
    """Whether ``path`` is a whole SB3 zip: its directory reads and names the ``data`` entry.
    A zip cut short after one of its ``.pth`` entries (themselves zips, stored as they are)
    ends with that entry's directory, which `zipfile.is_zipfile` takes for the file's."""
    try:
        with zipfile.ZipFile(path) as archive:
            return "data" in archive.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def build_model(cfg: TrainConfig, algo: type, envs, resume: bool):
    """A new model, or the newest checkpoint's when resuming."""
    run_dir = cfg.run_dir
    if resume:
        checkpoint = latest_checkpoint(run_dir)  # there is one: prepare_run_dir checked
        envs = resumed_normalization(checkpoint, envs)
        model = algo.load(checkpoint, env=envs, device="cpu", tensorboard_log=str(run_dir / "tb"))
        buffer = checkpoint.with_name(
            checkpoint.name.replace("model_", "model_replay_buffer_").replace(".zip", ".pkl")
        )
        if hasattr(model, "load_replay_buffer") and buffer.exists():
            model.load_replay_buffer(buffer)
        print(f"resuming {run_dir} from {checkpoint.name} ({model.num_timesteps:,} env steps)")
        return model
    return algo(
        cfg.policy,
        envs,
        seed=cfg.seed,
        device="cpu",
        tensorboard_log=str(run_dir / "tb"),
        policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
        **resolve_algo_kwargs(cfg.algo_kwargs),
    )


def resumed_normalization(checkpoint: Path, envs):
    """``envs`` with the VecNormalize statistics saved beside ``checkpoint``, where it is
    normalised and they are there: the plain ``.npz``, else the ``.pkl`` of a run started
    before them (``--resume`` trusts its own run folder, whose zips and replay buffers SB3
    unpickles too)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if not isinstance(envs, VecNormalize):
        return envs
    plain, legacy = normalizer_path(checkpoint), legacy_normalizer_path(checkpoint)
    if plain.exists():
        return load_normalization(plain, envs.venv)
    if legacy.exists():
        return VecNormalize.load(str(legacy), envs.venv)
    return envs


# -- 4. the callbacks -------------------------------------------------------------------------
def make_callbacks(cfg: TrainConfig, eval_envs, deadline: float, resumed_at: int | None = None):
    """Checkpoints, seeded evaluations (with the best model) and the budget's stop; a run
    resumed at ``resumed_at`` env steps keeps its evaluations up to then and their best."""
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )

    class Checkpoint(CheckpointCallback):
        """SB3's checkpoints, with the normalisation as plain arrays instead of its pickle."""

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                save_normalizer(self.training_env, Path(self._checkpoint_path(extension="zip")))
            return super()._on_step()

    class SaveNormalizer(BaseCallback):
        """Saves the training envs' normalisation beside each new best model."""

        def _on_step(self) -> bool:
            save_normalizer(self.training_env, cfg.run_dir / "best_model.zip")
            return True

    class SeededEvalCallback(EvalCallback):
        """SB3's EvalCallback on the same scenes every time, logging the paper's grasp error."""

        longest_s = 0.0  # the longest evaluation's wall time so far

        def _init_callback(self) -> None:
            # The evaluation env is one in-process env beside subprocess training envs, on
            # purpose (the same wrappers, no extra worker); SB3 warns on the classes alone.
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=EVAL_ENV_TYPE_WARNING)
                super()._init_callback()

        def _on_step(self) -> bool:
            evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            if evaluating:
                self.eval_env.seed(cfg.eval.seed)
                self._grasp_errors: list[float] = []
                start = time.perf_counter()
            keep_going = super()._on_step()
            if evaluating:
                self.longest_s = max(self.longest_s, time.perf_counter() - start)
                errors = [e for e in self._grasp_errors if np.isfinite(e)]
                self.logger.record(
                    "eval/grasp_error_mm", float(np.mean(errors)) if errors else float("nan")
                )
            return keep_going

        def restore(self, log: Path, until_steps: int) -> None:
            """Take up the evaluations a run made up to ``until_steps`` (its checkpoint) and
            their best mean return, so that a resumed run neither loses its curve nor takes a
            worse model for its best."""
            data = np.load(log)
            keep = data["timesteps"] <= until_steps
            self.evaluations_timesteps = data["timesteps"][keep].tolist()
            self.evaluations_results = data["results"][keep].tolist()
            self.evaluations_length = data["ep_lengths"][keep].tolist()
            if "successes" in data.files:
                self.evaluations_successes = data["successes"][keep].tolist()
            if keep.any():
                self.best_mean_reward = float(np.max(np.mean(data["results"][keep], axis=1)))

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            super()._log_success_callback(locals_, globals_)
            if locals_["done"]:
                self._grasp_errors.append(
                    float(locals_["info"].get("grasp_error_mm", float("nan")))
                )

    class StopAtBudget(BaseCallback):
        """Ends training once what is left of the run's wall-clock budget is shorter than its
        longest evaluation so far: the final evaluation fits."""

        def __init__(self, evaluation: SeededEvalCallback) -> None:
            super().__init__()
            self.evaluation = evaluation

        def _on_step(self) -> bool:
            left = deadline - time.perf_counter()
            return cfg.budget_minutes is None or left > self.evaluation.longest_s

    per_env = max(cfg.n_envs, 1)
    evaluation = SeededEvalCallback(
        eval_envs,
        n_eval_episodes=cfg.eval.episodes,
        eval_freq=max(cfg.eval.freq_steps // per_env, 1),
        best_model_save_path=str(cfg.run_dir),
        log_path=str(cfg.run_dir / "eval"),
        deterministic=True,
        callback_on_new_best=SaveNormalizer(),
    )
    log = cfg.run_dir / "eval" / "evaluations.npz"
    if resumed_at is not None and log.exists():
        evaluation.restore(log, resumed_at)
    return CallbackList([
        StopAtBudget(evaluation),
        Checkpoint(
            save_freq=max(cfg.checkpoint_freq_steps // per_env, 1),
            save_path=str(cfg.run_dir / "checkpoints"),
            name_prefix="model",
            save_replay_buffer=True,
        ),
        evaluation,
    ])  # fmt: skip


def save_normalizer(envs, model_path: Path) -> None:
    """Write the VecNormalize statistics of ``envs`` (if any) beside ``model_path``, as plain
    arrays (`ebvs_gym.train.artifacts.save_normalization`)."""
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    vec_normalize = unwrap_vec_normalize(envs)
    if vec_normalize is not None:
        save_normalization(vec_normalize, normalizer_path(model_path))


# -- 5. the learning curve ----------------------------------------------------------------------
def training_returns(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(env steps, mean training-episode return) from the run's TensorBoard logs."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    points: dict[int, float] = {}
    for log_dir in sorted((run_dir / "tb").glob("*/")):  # a resumed run adds a directory
        events = EventAccumulator(str(log_dir))
        events.Reload()
        if "rollout/ep_rew_mean" in events.Tags()["scalars"]:
            points.update((e.step, e.value) for e in events.Scalars("rollout/ep_rew_mean"))
    steps = np.array(sorted(points))
    return steps, np.array([points[k] for k in steps])


def plot_learning_curve(run_dir: Path) -> Path | None:
    """PNG of training and evaluation return, and evaluation success, against env steps."""
    log = run_dir / "eval" / "evaluations.npz"
    if not log.exists():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(log)
    steps, returns = data["timesteps"], data["results"].mean(axis=1)
    fig, ax = plt.subplots(figsize=(6, 4))
    train_steps, train_returns = training_returns(run_dir)
    if len(train_steps):
        ax.plot(train_steps, train_returns, "-", color="tab:gray", label="training return")
    ax.plot(steps, returns, "o-", label="evaluation return")
    ax.set(xlabel="env steps", ylabel="mean return", title=run_dir.name)
    handles, labels = ax.get_legend_handles_labels()
    if "successes" in data:
        twin = ax.twinx()
        twin.plot(
            steps,
            data["successes"].mean(axis=1),
            "s--",
            color="tab:green",
            label="evaluation success rate",
        )
        twin.set(ylabel="evaluation success rate (green)", ylim=(-0.05, 1.05))
        more = twin.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    # One legend for both axes, below them, where it hides no point.
    ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=len(handles),
        fontsize=8,
        frameon=False,
    )
    fig.tight_layout()
    path = run_dir / "learning_curve.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


# -- the program -----------------------------------------------------------------------------------
def prepare_run_dir(run_dir: Path, resume: bool, overwrite: bool) -> None:
    """A run folder holds one run: a new run needs an empty (or no) folder, a resumed one a
    checkpoint.

    Raises:
        ConfigError: the folder cannot be written, holds a run and neither ``resume`` nor
            ``overwrite`` is set, or ``resume`` finds no checkpoint.
    """
    problem = unwritable(run_dir)
    if problem is not None:
        raise ConfigError(f"the run folder {run_dir} (runs_dir/name): {problem}")
    if resume:
        if latest_checkpoint(run_dir) is None:
            raise ConfigError(f"--resume: no checkpoint in {run_dir / 'checkpoints'}")
        return
    if run_dir.exists() and any(run_dir.iterdir()):
        if not overwrite:
            raise ConfigError(
                f"{run_dir} holds a run already: --resume continues it, --overwrite replaces "
                "it, name=NEW starts another"
            )
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)


def train(cfg: TrainConfig, resume: bool = False, progress: bool = True, overwrite: bool = False):
    """Train (or resume) one run; returns the model.

    Raises:
        ConfigError: a bad config, or a run folder that holds another run (see
            `prepare_run_dir`), before any env is built.
    """
    import torch

    algo = check_config(cfg)
    torch.set_num_threads(cfg.torch_threads)
    run_dir = cfg.run_dir
    prepare_run_dir(run_dir, resume, overwrite)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    envs = make_envs(cfg, cfg.n_envs, cfg.seed, cfg.vec_env)
    eval_envs = make_envs(cfg, 1, cfg.eval.seed, "dummy", training=False)
    try:
        start = time.perf_counter()
        model = build_model(cfg, algo, envs, resume)
        already = model.num_timesteps
        if cfg.pretrain is not None and not resume:  # a checkpoint holds the cloned policy
            pretrain(cfg, model, progress)
        deadline = start + 60.0 * (cfg.budget_minutes or 0.0)
        callbacks = make_callbacks(cfg, eval_envs, deadline, already if resume else None)
        model.learn(
            total_timesteps=max(cfg.total_steps - already, 0),
            callback=callbacks,
            progress_bar=progress,
            reset_num_timesteps=not resume,
            tb_log_name="tb",
        )
        evaluate_now(callbacks)
        model.save(run_dir / "final_model.zip")
        save_normalizer(model.get_env(), run_dir / "final_model.zip")
        summary = {
            "env_steps": int(model.num_timesteps),
            "wall_s": time.perf_counter() - start,
            "resumed_from": already,
        }
        (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        plot_learning_curve(run_dir)
    finally:
        envs.close()
        eval_envs.close()
    return model


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(
        prog="ebvs-train",
        description="Train an SB3 agent on an EBVS task.",
        formatter_class=argparse.HelpFormatter,
    )
    parser.add_argument("config", help=train_config_help())
    parser.add_argument(
        "overrides",
        nargs="*",
        help="key=value overrides, e.g. total_steps=10000 algo_kwargs.n_steps=64",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue from the run's newest checkpoint"
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace the run folder's earlier run"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_intermixed_args(argv)  # overrides may follow --resume
    try:
        cfg = load_train_config(args.config, args.overrides)
        train(cfg, resume=args.resume, progress=not args.no_progress, overwrite=args.overwrite)
    except ConfigError as exc:
        parser.error(str(exc))
    print(f"run saved in {cfg.run_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
