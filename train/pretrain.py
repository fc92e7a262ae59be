"""Behaviour cloning, and DAgger, of an SB3 policy from a Minari dataset of expert episodes.

The policy trained is ``model.policy`` itself: the object that PPO or SAC then fine-tunes,
that ``model.save`` writes and ``ALGO.load`` reads back. The loss follows the policy's kind:

* actor-critic (PPO, A2C; Mlp, Cnn and MultiInput policies): the negative log-likelihood of
  the expert's action under the policy's distribution, minus a small entropy bonus (the
  ``imitation`` library's BC);
* squashed actors (SAC, TD3): the mean squared error between the actor's deterministic action
  and the expert's, scaled to the actor's [-1, 1] and clipped there.

Each transition weighs 1 in the loss, but for the suction's switches, which weigh
``pretrain.switch_weight``: a pick and place has one release a demonstration.

Observations go through ``policy.obs_to_tensor`` and the policy's own preprocessing (images
divided by 255 as in RL); with a VecNormalize, its observation statistics are first set from
the dataset and the policy learns from normalised observations, as it will see them in RL.
A model whose envs stack frames (SB3's VecFrameStack: ebvs-train's ``frame_stack``) learns
from each episode's observations stacked as VecFrameStack stacks them, DAgger's too.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from ebvs_gym.train.agents import FrameStack
from ebvs_gym.train.config import PretrainConfig
from ebvs_gym.train.record import datasets_root
from gymnasium import spaces

from ebvs_gym.config import ConfigError

if TYPE_CHECKING:
    import torch as th
    from ebvs_gym.train.agents import PolicyPredictor
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

__all__ = ["behaviour_clone", "dagger", "load_transitions"]

Obs = np.ndarray | dict[str, np.ndarray]
Episode = tuple[Obs, np.ndarray]  # observations and actions, one observation per action
ENT_WEIGHT = 1e-3  # entropy bonus of actor-critic cloning (imitation's BC default)
CSV_FIELDS = ("round", "epoch", "train_loss", "val_loss", "val_action_mse")


# -- the dataset ------------------------------------------------------------------------------
def _model_view(space: spaces.Space, vec_normalize: VecNormalize | None) -> spaces.Space:
    """The observation space a model built on ``vec_normalize`` has for a raw ``space``.

    VecNormalize turns the image spaces it normalises into float Boxes (SB3 GH #1214).
    """
    from stable_baselines3.common.preprocessing import is_image_space

    if vec_normalize is None or not vec_normalize.norm_obs:
        return space

    def view(box: spaces.Space) -> spaces.Space:
        clip = vec_normalize.clip_obs
        return spaces.Box(-clip, clip, box.shape, np.float32) if is_image_space(box) else box

    if isinstance(space, spaces.Dict):
        keys = vec_normalize.norm_obs_keys or []
        return spaces.Dict({k: view(s) if k in keys else s for k, s in space.spaces.items()})
    return view(space)


def _frame_stack(model: BaseAlgorithm | None) -> int:
    """How many observations the model's envs stack (SB3's VecFrameStack), 1 for none."""
    from stable_baselines3.common.vec_env import VecFrameStack, unwrap_vec_wrapper

    env = None if model is None else model.get_env()
    stacking = None if env is None else unwrap_vec_wrapper(env, VecFrameStack)
    return 1 if stacking is None else stacking.stacked_obs.n_stack


def _subspace(space: spaces.Space, keys: list[str] | None) -> spaces.Space:
    """The entries ``keys`` of a Dict space (all of them for None, or another space)."""
    if keys is None or not isinstance(space, spaces.Dict):
        return space
    return spaces.Dict({k: space[k] for k in keys})


def _load_episodes(
    dataset_id: str,
    data_path: str | None,
    model: BaseAlgorithm | None = None,
    vec_normalize: VecNormalize | None = None,
) -> list[Episode]:
    import minari
    from minari.storage import get_dataset_path

    with datasets_root(data_path):
        root = get_dataset_path()
        try:
            dataset = minari.load_dataset(dataset_id)
        except FileNotFoundError:
            option = "" if data_path is None else f" --data-path {data_path}"
            raise ConfigError(
                f"pretrain.dataset {dataset_id!r}: no such Minari dataset under {root}; record "
                f"it first, e.g. `ebvs-record --policy ebvs --env ENV_ID --obs-mode OBS_MODE "
                f"--episodes 100 --out {dataset_id}{option}`, or set pretrain.data_path to "
                f"where it was recorded"
            ) from None
        space = dataset.observation_space
        keys = None
        if model is not None and isinstance(model.observation_space, spaces.Dict):
            keys = list(model.observation_space.spaces)  # obs_keys: the entries it takes
            if isinstance(space, spaces.Dict) and set(keys) <= set(space.spaces):
                space = _subspace(space, keys)
        n_stack = _frame_stack(model)
        stack = FrameStack(space, n_stack)
        if model is not None:
            seen = _model_view(stack.observation_space, vec_normalize)
            if seen != model.observation_space or dataset.action_space != model.action_space:
                frames = f" ({n_stack} stacked: {seen})" if n_stack > 1 else ""
                raise ConfigError(
                    f"pretrain.dataset {dataset_id!r} holds observations "
                    f"{dataset.observation_space}{frames} and actions {dataset.action_space}, "
                    f"but the model takes {model.observation_space} and {model.action_space}: "
                    f"record one with the run's env_id, obs_mode and env_config (ebvs-record "
                    f"--env, --obs-mode, --config, --surface-size), or name one that matches"
                )
        episodes = [
            (_stacked(stack, _entries(e.observations, keys), len(e.actions)), e.actions)
            for e in dataset.iterate_episodes()
        ]
    if not episodes:
        raise ConfigError(f"pretrain.dataset {dataset_id!r} has no episodes: re-record it")
    return episodes


def _entries(observations: Obs, keys: list[str] | None) -> Obs:
    """The entries ``keys`` of dict observations (all of them for None, or a plain array)."""
    if keys is None or not isinstance(observations, dict):
        return observations
    return {k: observations[k] for k in keys}


def _stacked(stack: FrameStack, observations: Obs, length: int) -> Obs:
    """An episode's first ``length`` observations, each stacked with those before it (one
    per action: the last, after the last action, is dropped)."""
    if stack.n_stack == 1:  # nothing to stack: the rows as they are, sliced (8x faster)
        return _take(observations, slice(0, length))
    return _rows([stack(_take(observations, t), t == 0) for t in range(length)])


def _take(observations: Obs, index: int | slice) -> Obs:
    """Row (or rows) ``index`` of an episode's observations, entry by entry for dict ones."""
    if isinstance(observations, dict):
        return {k: np.asarray(v)[index] for k, v in observations.items()}
    return np.asarray(observations)[index]


def _rows(rows: list[Obs]) -> Obs:
    """Observations one by one as an episode's: arrays (or dicts of them) a row each."""
    if isinstance(rows[0], dict):
        return {k: np.stack([row[k] for row in rows]) for k in rows[0]}
    return np.stack(rows)


def _concat(parts: list[Obs]) -> Obs:
    if isinstance(parts[0], dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts)


def _load_demonstrations(
    cfg: PretrainConfig, model: BaseAlgorithm, vec_normalize: VecNormalize | None
) -> list[Episode]:
    """The episodes of ``cfg.dataset`` and then of each of ``cfg.extra_datasets``."""
    return [
        episode
        for dataset_id in (cfg.dataset, *cfg.extra_datasets)
        for episode in _load_episodes(dataset_id, cfg.data_path, model, vec_normalize)
    ]


def load_transitions(
    dataset_id: str,
    data_path: str | None = None,
    model: BaseAlgorithm | None = None,
    vec_normalize: VecNormalize | None = None,
) -> tuple[Obs, np.ndarray]:
    """Every episode's (observation, action) pairs; each episode's last observation dropped.

    Args:
        dataset_id: a Minari dataset id, e.g. ``ebvs/reach-v1-expert-v0``.
        data_path: the datasets directory (Minari's MINARI_DATASETS_PATH); None: Minari's.
        model: when given, the dataset's spaces must be the model's.
        vec_normalize: the VecNormalize the model was built on, if any (it changes the
            model's view of image spaces).

    Returns:
        Observations (an array, or a dict of arrays for Dict spaces) and actions, stacked.

    Raises:
        ConfigError: no such dataset, no episodes, spaces other than the model's.
    """
    episodes = _load_episodes(dataset_id, data_path, model, vec_normalize)
    return _concat([o for o, _ in episodes]), np.concatenate([a for _, a in episodes])


# -- the losses -------------------------------------------------------------------------------
def _check_policy(model: BaseAlgorithm) -> None:
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
    from stable_baselines3.common.policies import ActorCriticPolicy

    if not isinstance(model.action_space, spaces.Box):
        raise ConfigError(f"behaviour cloning needs Box actions, not {model.action_space}")
    if isinstance(model.policy, RecurrentActorCriticPolicy):
        raise ConfigError(
            "behaviour cloning of recurrent policies (RecurrentPPO) is not supported: clone a "
            "feed-forward policy (ppo, a2c, sac, td3) or set pretrain to null"
        )
    if not isinstance(model.policy, ActorCriticPolicy) and not hasattr(model.policy, "actor"):
        raise ConfigError(
            f"behaviour cloning supports actor-critic (PPO, A2C) and actor (SAC, TD3) "
            f"policies, not {type(model.policy).__name__}"
        )


def _losses(
    model: BaseAlgorithm,
    obs: dict[str, th.Tensor] | th.Tensor,
    targets: th.Tensor,
    weights: th.Tensor,
) -> tuple[th.Tensor, th.Tensor]:
    """(The cloning loss, weighted per transition, and the deterministic action's mean squared
    error, unweighted) on a batch."""
    import torch as th
    from stable_baselines3.common.policies import ActorCriticPolicy

    policy = model.policy
    total = weights.sum()  # a sum over the weights, not a mean of shares: with every weight 1,
    # the loss is the plain mean to the last bit
    if isinstance(policy, ActorCriticPolicy):
        distribution = policy.get_distribution(obs)  # evaluate_actions' log-prob, sans values
        loss = -(weights * distribution.log_prob(targets)).sum() / total
        entropy = distribution.entropy()
        if entropy is not None:
            loss = loss - ENT_WEIGHT * entropy.mean()
        actions = distribution.mode()
        if not policy.squash_output:  # what predict sends the env
            space = model.action_space
            low, high = (th.as_tensor(b, device=policy.device) for b in (space.low, space.high))
            actions = th.clamp(actions, low, high)
        return loss, th.mean((actions - targets) ** 2)
    actions = policy._predict(obs, deterministic=True)
    squared = (actions - targets) ** 2
    return (weights[:, None] * squared).sum() / (total * squared.shape[1]), squared.mean()


def _weights(actions: np.ndarray, switch_weight: float) -> np.ndarray:
    """An episode's loss weights: ``switch_weight`` where the suction command (the action's
    last entry) changes sign from the step before, 1 elsewhere."""
    suction_on = actions[:, -1] > 0
    weights = np.ones(len(actions), np.float32)
    weights[1:][suction_on[1:] != suction_on[:-1]] = switch_weight
    return weights


def _targets(model: BaseAlgorithm, actions: np.ndarray) -> np.ndarray:
    """Expert actions in the policy's units: scaled to [-1, 1] and clipped for squashed ones."""
    if model.policy.squash_output:
        return np.clip(model.policy.scale_action(actions), -1.0, 1.0)
    return actions


# -- the training loop ------------------------------------------------------------------------
def _seed(model: BaseAlgorithm) -> int:
    return 0 if model.seed is None else int(model.seed)


def _set_obs_rms(vec_normalize: VecNormalize, observations: Obs) -> None:
    """VecNormalize's observation statistics from the dataset's (the keys it normalises)."""
    if not vec_normalize.norm_obs:
        return
    if isinstance(vec_normalize.obs_rms, dict):
        pairs = [(rms, observations[k]) for k, rms in vec_normalize.obs_rms.items()]
    else:
        pairs = [(vec_normalize.obs_rms, observations)]
    for rms, x in pairs:
        rms.mean = x.mean(axis=0, dtype=np.float64)
        rms.var = x.var(axis=0, dtype=np.float64)
        rms.count = float(len(x))


class _Batches:
    """Observations, targets and loss weights as tensors, cut into mini-batches."""

    def __init__(
        self, model: BaseAlgorithm, observations: Obs, targets: np.ndarray, weights: np.ndarray
    ):
        import torch as th

        device = model.policy.device
        self.obs, _ = model.policy.obs_to_tensor(observations)
        self.targets = th.as_tensor(targets, dtype=th.float32, device=device)
        self.weights = th.as_tensor(weights, dtype=th.float32, device=device)

    def __len__(self) -> int:
        return len(self.targets)

    def __call__(self, size: int, generator: th.Generator | None = None) -> Iterator[tuple]:
        import torch as th

        n = len(self)
        order = th.arange(n) if generator is None else th.randperm(n, generator=generator)
        for start in range(0, n, size):
            idx = order[start : start + size]
            if isinstance(self.obs, dict):
                obs = {k: v[idx] for k, v in self.obs.items()}
            else:
                obs = self.obs[idx]
            yield obs, self.targets[idx], self.weights[idx]


def _evaluate(model: BaseAlgorithm, data: _Batches | None, batch_size: int) -> tuple[float, float]:
    """Mean (loss, action MSE) over ``data``; NaN when there is none."""
    import torch as th

    if data is None:
        return float("nan"), float("nan")
    loss = mse = 0.0
    with th.no_grad():
        for obs, targets, weights in data(batch_size):
            batch_loss, batch_mse = _losses(model, obs, targets, weights)
            loss += batch_loss.item() * weights.sum().item()
            mse += batch_mse.item() * len(targets)
    return loss / data.weights.sum().item(), mse / len(data)


def _fit(
    model: BaseAlgorithm,
    cfg: PretrainConfig,
    episodes: list[Episode],
    log_dir: Path,
    vec_normalize: VecNormalize | None,
    progress: bool,
    round_: int,
) -> dict[str, Any]:
    """``cfg.epochs`` of cloning on ``episodes``, validated on held-out episodes."""
    import torch as th
    from tqdm.auto import tqdm

    start = time.perf_counter()
    policy = model.policy
    order = np.random.default_rng([_seed(model), round_]).permutation(len(episodes))
    wanted = max(round(cfg.validation_fraction * len(episodes)), int(cfg.validation_fraction > 0))
    n_val = min(wanted, len(episodes) - 1)  # at least one episode each, when there are two
    if vec_normalize is not None:
        _set_obs_rms(vec_normalize, _concat([o for o, _ in episodes]))

    def batches(indices: np.ndarray) -> _Batches | None:
        if len(indices) == 0:
            return None
        obs = _concat([episodes[i][0] for i in indices])
        obs = obs if vec_normalize is None else vec_normalize.normalize_obs(obs)
        actions = np.concatenate([episodes[i][1] for i in indices])
        weights = np.concatenate([_weights(episodes[i][1], cfg.switch_weight) for i in indices])
        return _Batches(model, obs, _targets(model, actions), weights)

    train, val = batches(order[n_val:]), batches(order[:n_val])
    optimizer = th.optim.Adam(policy.parameters(), lr=cfg.learning_rate)
    generator = th.Generator().manual_seed(_seed(model) + round_)
    log_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    with (log_dir / "pretrain.csv").open("w" if round_ == 0 else "a", newline="") as file:
        writer = csv.writer(file)
        if round_ == 0:
            writer.writerow(CSV_FIELDS)
        policy.set_training_mode(False)
        train_loss = _evaluate(model, train, cfg.batch_size)[0]  # epoch 0: before any step
        bar = tqdm(range(cfg.epochs + 1), desc=f"cloning (round {round_})", disable=not progress)
        for epoch in bar:
            if epoch > 0:
                policy.set_training_mode(True)
                total = 0.0
                for obs, targets, weights in train(cfg.batch_size, generator):
                    loss, _ = _losses(model, obs, targets, weights)
                    optimizer.zero_grad()
                    loss.backward()
                    optimizer.step()
                    total += loss.item() * weights.sum().item()
                train_loss = total / train.weights.sum().item()
                policy.set_training_mode(False)
            row = (round_, epoch, train_loss, *_evaluate(model, val, cfg.batch_size))
            writer.writerow(row)
            file.flush()
            rows.append(row)
            bar.set_postfix(train=f"{row[2]:.4g}", val=f"{row[3]:.4g}", mse=f"{row[4]:.3g}")
    actor_target = getattr(policy, "actor_target", None)  # TD3's: a copy of the actor
    if actor_target is not None:
        actor_target.load_state_dict(policy.actor.state_dict())
    _plot_curve(log_dir, f"cloning {cfg.dataset}")
    return {
        "epochs": cfg.epochs,
        "episodes": len(episodes),
        "transitions": len(train) + (len(val) if val else 0),
        "validation_transitions": len(val) if val else 0,
        "first_val_loss": rows[0][3],
        "first_val_action_mse": rows[0][4],
        "final_train_loss": rows[-1][2],
        "final_val_loss": rows[-1][3],
        "final_val_action_mse": rows[-1][4],
        "seconds": time.perf_counter() - start,
    }


def _plot_curve(log_dir: Path, title: str) -> Path:
    """``pretrain_curve.png``: losses and action MSE against epochs, DAgger rounds marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with (log_dir / "pretrain.csv").open() as file:
        rows = list(csv.DictReader(file))
    x = np.arange(len(rows))
    column = {k: np.array([float(r[k]) for r in rows]) for k in CSV_FIELDS}
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(x, column["train_loss"], label="training loss")
    ax.plot(x, column["val_loss"], label="validation loss")
    twin = ax.twinx()
    twin.plot(x, column["val_action_mse"], "--", color="tab:green", label="validation action MSE")
    twin.set(ylabel="action MSE", yscale="log")
    for start in np.flatnonzero(np.diff(column["round"])) + 1:
        ax.axvline(
            start, color="tab:gray", linestyle=":", label=f"DAgger round {rows[start]['round']}"
        )
    ax.set(xlabel="epoch (all rounds)", ylabel="loss", title=title)
    fig.legend(loc="outside upper center", ncols=3, fontsize=8)
    path = log_dir / "pretrain_curve.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def behaviour_clone(
    model: BaseAlgorithm,
    cfg: PretrainConfig,
    log_dir: Path,
    vec_normalize: VecNormalize | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Train ``model.policy`` to imitate the actions of ``cfg.dataset`` and
    ``cfg.extra_datasets``.

    Args:
        model: an SB3 model (PPO, A2C, SAC, TD3); its policy is trained in place.
        cfg: the dataset, epochs, batch size, learning rate and validation split.
        log_dir: gets ``pretrain.csv`` (losses per epoch; epoch 0 is before training) and
            ``pretrain_curve.png``.
        vec_normalize: the VecNormalize the model's envs are wrapped in, if any: its
            observation statistics are set from the dataset, and cloning sees its output.
        progress: show a progress bar.

    Returns:
        Epochs, episodes, transitions, first and final losses, seconds.

    Raises:
        ConfigError: no such dataset, spaces other than the model's, an unsupported policy.
    """
    _check_policy(model)
    episodes = _load_demonstrations(cfg, model, vec_normalize)
    return _fit(model, cfg, episodes, Path(log_dir), vec_normalize, progress, round_=0)


# -- DAgger -----------------------------------------------------------------------------------
def _rollout(
    model: BaseAlgorithm,
    env: gym.Env,
    expert: PolicyPredictor,
    seed: int,
    vec_normalize: VecNormalize | None,
) -> tuple[Episode, bool]:
    """One episode of the learner acting, the expert labelling: (labelled episode, success).

    The expert reads every raw observation; the learner its obs_keys, stacked as its envs
    stack them, and that is what the episode holds.
    """
    obs, _ = env.reset(seed=seed)
    observations, labels, state, start = [], [], None, True
    keys = list(getattr(model.observation_space, "spaces", {})) or None
    stack = FrameStack(_subspace(env.observation_space, keys), _frame_stack(model))
    while True:
        label, state = expert.predict(
            obs, state=state, episode_start=np.array([start]), deterministic=True
        )
        seen = stack(_entries(obs, keys), start)
        normalized = seen if vec_normalize is None else vec_normalize.normalize_obs(seen)
        action, _ = model.predict(normalized, deterministic=True)
        observations.append(seen)
        labels.append(np.asarray(label, dtype=np.float32))
        obs, _, terminated, truncated, info = env.step(action)
        start = False
        if terminated or truncated:
            break
    return (_rows(observations), np.stack(labels)), bool(info.get("is_success", False))


def dagger(
    model: BaseAlgorithm,
    cfg: PretrainConfig,
    make_env: Callable[[], gym.Env],
    log_dir: Path,
    expert_factory: Callable[[gym.Env], PolicyPredictor] | None = None,
    vec_normalize: VecNormalize | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Behaviour cloning on ``cfg.dataset`` (and ``cfg.extra_datasets``), then
    ``cfg.dagger_rounds`` rounds of DAgger.

    Each round the learner acts (deterministically) for ``cfg.dagger_episodes`` episodes in a
    fresh env from ``make_env``, while the expert shadows it: fed every observation the
    learner sees, so that its phase machine follows the episode, it labels each state with
    its action. The policy is then cloned again for ``cfg.epochs`` on the dataset plus every
    labelled episode so far. The round's success rate is the learner's before that retraining.

    Args:
        model, cfg, log_dir, vec_normalize, progress: as for `behaviour_clone`; the CSV gets
            every round's epochs (round 0 is the cloning on the dataset alone).
        make_env: a single env like the training envs (raw observations, no VecNormalize).
        expert_factory: the labelling policy for an env; by default
            ``ebvs_gym.train.agents.load_policy(cfg.expert, env)``.

    Returns:
        ``behaviour_cloning`` (as `behaviour_clone` returns) and ``rounds``: per round its
        success rate, episodes, labelled transitions, transitions in all, final losses.

    Raises:
        ConfigError: as for `behaviour_clone`; an expert that cannot read the learner's
            observations (EBVSPolicy needs "features": not a "surfaces"-only learner).
    """
    from ebvs_gym.train.agents import load_policy
    from tqdm.auto import tqdm

    _check_policy(model)
    factory = expert_factory or (lambda env: load_policy(cfg.expert, env))
    probe = make_env()
    try:
        factory(probe)
    except ValueError as exc:
        raise ConfigError(
            f"DAgger: the expert {cfg.expert!r} cannot label the learner's observations "
            f"({exc}); a learner on obs_mode 'surfaces' shows it no features: use obs_mode "
            f"'dict' or 'features', or set pretrain.dagger_rounds=0"
        ) from None
    finally:
        probe.close()
    log_dir = Path(log_dir)
    episodes = _load_demonstrations(cfg, model, vec_normalize)
    summary = {"behaviour_cloning": _fit(model, cfg, episodes, log_dir, vec_normalize, progress, 0)}
    rounds = []
    for round_ in range(1, cfg.dagger_rounds + 1):
        env = make_env()
        try:
            expert = factory(env)
            seeds = _seed(model) + 1_000 * round_ + np.arange(cfg.dagger_episodes)
            runs = [
                _rollout(model, env, expert, int(s), vec_normalize)
                for s in tqdm(seeds, desc=f"DAgger round {round_}", disable=not progress)
            ]
        finally:
            env.close()
        episodes += [episode for episode, _ in runs]
        fit = _fit(model, cfg, episodes, log_dir, vec_normalize, progress, round_)
        rounds.append({
            "round": round_,
            "success_rate": float(np.mean([success for _, success in runs])),
            "episodes": len(runs),
            "labelled": sum(len(actions) for (_, actions), _ in runs),
            "transitions": fit["transitions"],
            "final_val_loss": fit["final_val_loss"],
            "final_val_action_mse": fit["final_val_action_mse"],
        })  # fmt: skip
    summary["rounds"] = rounds
    return summary
