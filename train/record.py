"""``ebvs-record``: a policy's seeded episodes as a Minari dataset (offline RL, cloning).

The dataset stores what a learner sees (obs mode ``features``, ``surfaces``, ``dict`` or the
privileged ``state``), whatever the recording policy is fed (the scripted controller: the
features). Episode ``i`` of every shape is reset with ``seed + i``, as in ``ebvs-eval``; its
seed, shape and metrics go into its Minari episode metadata.

Example::

    ebvs-record --policy ebvs --env ebvs_gym/EBVSPick-v0 --episodes 50 --shape all \\
        --obs-mode surfaces --surface-size 64 48 --out pick-expert
    # -> Minari dataset "ebvs/pick-expert-v0" in ~/.minari/datasets (or --data-path)
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import os
import re
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from ebvs_gym.train.agents import (
    SPEC_FORMS,
    PolicyPredictor,
    algorithm_class,
    ensemble_members,
    is_ensemble,
    is_scripted,
    load_policy,
    policy_obs_mode,
)
from ebvs_gym.train.artifacts import add_trust_pickle_option
from ebvs_gym.train.cli import OneLineParser, env_config_help, policy_help, positive_int
from ebvs_gym.train.episodes import run_episode
from ebvs_gym.train.records import EpisodeResult
from tqdm import tqdm

import ebvs_gym
from ebvs_gym.cli import unwritable
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.base import OBS_MODES, UnsupportedShapeError, make_observation_space
from ebvs_gym.envs.config import EnvConfig, base_config_of, load_env_config
from ebvs_gym.envs.task import shape_choices
from ebvs_gym.sim.shapes import PAPER_SHAPES

if TYPE_CHECKING:
    from minari import MinariDataset
    from minari.data_collector import EpisodeBuffer

__all__ = [
    "RecordError",
    "build_parser",
    "dataset_id_for",
    "datasets_root",
    "episode_metadata",
    "main",
    "record",
]

DEFAULT_NAMESPACE = "ebvs"
# Written into every episode's Minari metadata (beside Minari's id, total_steps, rewards_*).
EPISODE_FIELDS = (
    "seed",
    "shape",
    "is_success",
    "grasp_error_mm",  # NaN when the cups never attached (always so for Reach)
    "n_switch",  # tracking losses while servoing at the working height (the paper's N_switch)
    "n_switch_total",  # including the descent's, where corners leave the view by design
    "steps",
    "time_s",
    "failure",  # "" when none
)
EXPERT_NAME = "ebvs_gym.policies.EBVSPolicy"  # Minari's algorithm_name for --policy ebvs
METADATA_KEY = "ebvs_recording"  # the dataset-level entry: how the dataset was made
_MINARI_NAGS = r"`(code_permalink|author_email)` is set to None"


class RecordError(ValueError):
    """A bad argument of `record`: ``ebvs-record`` prints it as one line and exits 2."""


class _Recorder(gym.Wrapper):
    """Feeds the policy its obs mode and keeps every episode in the recorded one, for Minari.

    The env below is built in a mode both come from: either, "dict" (surfaces and features),
    or any for "state". `episodes`: a buffer per reset, with steps + 1 observations.

    With ``action_noise`` > 0 the env executes the policy's twist plus Gaussian noise of that
    standard deviation (action units, clipped to the space; suction as chosen) and the buffer
    keeps the policy's own action: DART (Laskey et al., 2017), demonstrations that show the
    expert correcting the drifts a student makes. The noise is seeded by the episode's seed.
    """

    def __init__(self, env: gym.Env, recorded: str, policy: str, action_noise: float = 0.0):
        super().__init__(env)
        self.recorded, self.policy = recorded, policy
        self.observation_space = make_observation_space(env.unwrapped.config, policy)
        self.episodes: list[EpisodeBuffer] = []
        self.action_noise = action_noise
        self._rng = np.random.default_rng(0)

    def _view(self, observation: Any, mode: str) -> Any:
        unwrapped: Any = self.env.unwrapped
        if mode == unwrapped.obs_mode:
            return observation
        return unwrapped._state() if mode == "state" else observation[mode]

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        from minari.data_collector import EpisodeBuffer

        observation, info = self.env.reset(seed=seed, options=options)
        self._rng = np.random.default_rng([0 if seed is None else seed, 1])
        recorded = [self._view(observation, self.recorded)]
        self.episodes.append(EpisodeBuffer(seed=seed, observations=recorded, actions=[], infos={}))
        return self._view(observation, self.policy), info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        executed = np.array(action, dtype=np.float32, copy=True)
        if self.action_noise > 0.0:  # the twist entries; the last is suction
            executed[:-1] += self._rng.normal(0.0, self.action_noise, len(executed) - 1)
            np.clip(executed, self.action_space.low, self.action_space.high, out=executed)
        observation, reward, terminated, truncated, info = self.env.step(executed)
        episode = self.episodes[-1]
        episode.observations.append(self._view(observation, self.recorded))
        episode.actions.append(action)
        episode.rewards.append(reward)
        episode.terminations.append(terminated)
        episode.truncations.append(truncated)
        return self._view(observation, self.policy), reward, terminated, truncated, info


def _columns(rows: list[Any]) -> list[Any] | dict[str, Any]:
    """Per-step observations as Minari stores them: a list, or a dict of lists (Dict spaces)."""
    if isinstance(rows[0], Mapping):
        return {key: _columns([row[key] for row in rows]) for key in rows[0]}
    return rows


def dataset_id_for(name: str) -> str:
    """The Minari dataset id for ``--out NAME``: ``ebvs/NAME-v0`` unless NAME names its own.

    ``pick-expert`` -> ``ebvs/pick-expert-v0``; ``lab/pick-expert`` -> ``lab/pick-expert-v0``;
    ``pick-expert-v3`` -> ``ebvs/pick-expert-v3``; ``lab/pick-expert-v3`` stays.

    Raises:
        RecordError: a name Minari cannot take.
    """
    from minari.dataset.minari_dataset import parse_dataset_id

    dataset_id = name.strip().strip("/")
    if "/" not in dataset_id:
        dataset_id = f"{DEFAULT_NAMESPACE}/{dataset_id}"
    if not re.search(r"-v\d+$", dataset_id):
        dataset_id += "-v0"
    try:
        namespace, dataset, _ = parse_dataset_id(dataset_id)
    except (ValueError, TypeError):
        namespace, dataset = None, ""
    if not namespace or not dataset or "//" in dataset_id:
        raise RecordError(
            f"--out {name!r} is not a valid dataset name: use letters, digits, '-' and '_', "
            f"as NAME, NAMESPACE/NAME or NAMESPACE/NAME-vN (the namespace of 2+ characters)"
        )
    return dataset_id


@contextlib.contextmanager
def datasets_root(data_path: str | Path | None) -> Iterator[Path]:
    """Minari's datasets folder: ``data_path`` (as MINARI_DATASETS_PATH) while inside; the
    recorder and behaviour cloning read and write datasets through it."""
    from minari.storage.datasets_root_dir import get_dataset_path

    previous = os.environ.get("MINARI_DATASETS_PATH")
    if data_path is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(data_path).expanduser().resolve())
    try:
        yield get_dataset_path()
    finally:
        os.environ.pop("MINARI_DATASETS_PATH", None)
        if previous is not None:
            os.environ["MINARI_DATASETS_PATH"] = previous


def _resolve_shapes(shapes: str | Sequence[str]) -> list[str]:
    """The shapes in recording order (``all`` spelled out), each checked."""
    names = [shapes] if isinstance(shapes, str) else list(shapes)
    names = [s for name in names for s in (PAPER_SHAPES if name == "all" else [name])]
    if not names or not set(names) <= set(shape_choices()):
        raise RecordError(
            f"shapes {shapes!r}: each must be one of {', '.join(shape_choices())}, all"
        )
    return names


def _policy_mode(policy_spec: str, obs_mode: str) -> str:
    """The obs mode the policy is fed; checks the spec (and the model file) on the way."""
    try:
        needed = policy_obs_mode(policy_spec)
        agents = [] if is_scripted(policy_spec) else [policy_spec]
        if is_ensemble(policy_spec):
            agents = ensemble_members(policy_spec)
        for agent in agents:
            algo, path = agent.split(":", 1)
            algorithm_class(algo)
            if not Path(path).is_file():
                raise FileNotFoundError(f"no trained model at {path} (from --policy {policy_spec})")
    except (ValueError, FileNotFoundError, ImportError) as exc:
        raise RecordError(str(exc)) from None
    return needed or obs_mode  # an agent with no config.yaml beside it: the recorded mode


def _load_checked(policy_spec: str, env: gym.Env, trust_pickle: bool = False) -> PolicyPredictor:
    """The policy, checked against the observations ``env`` feeds it."""
    try:
        policy = load_policy(policy_spec, env, trust_pickle)
    except (ValueError, FileNotFoundError, ImportError) as exc:
        raise RecordError(f"--policy {policy_spec}: {exc}") from None
    model = getattr(policy, "model", policy)  # a NormalizedPolicy holds its model
    takes, fed = getattr(model, "observation_space", None), env.observation_space
    if takes is not None and takes != fed:
        raise RecordError(
            f"--policy {policy_spec} takes observations {takes} but gets {fed}: record with "
            "the obs mode, --config and --surface-size it was trained with"
        )
    return policy


def episode_metadata(dataset: MinariDataset) -> list[dict[str, Any]]:
    """Every episode's Minari metadata as plain Python values (ints, floats, bools, str).

    Holds Minari's ``id``, ``seed``, ``total_steps`` and ``rewards_*`` and `EPISODE_FIELDS`.
    """
    rows = dataset.storage.get_episode_metadata(dataset.episode_indices)
    return [{k: v.item() if isinstance(v, np.generic) else v for k, v in m.items()} for m in rows]


def record(
    policy_spec: str,
    env_id: str,
    episodes: int,
    obs_mode: str,
    dataset_id: str,
    *,
    shapes: str | Sequence[str] = "random",
    seed: int = 0,
    config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
    surface_size: Sequence[int] | None = None,
    max_episode_steps: int | None = None,
    action_noise: float = 0.0,
    data_path: str | Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
    trust_pickle: bool = False,
) -> MinariDataset:
    """Record a policy's seeded episodes into a Minari dataset (lossless: no JPEG) and return it.

    The episodes stay in memory until all have run: an interrupted recording writes nothing,
    and an overwritten dataset is deleted only then. The dataset's env (and eval env) is
    ``env_id`` in ``obs_mode``, of the one shape recorded or "random".

    Args:
        policy_spec: ``ebvs`` (the scripted controller) or ``ALGO:PATH`` (a trained SB3 zip).
        env_id: an EBVS env id, e.g. ``ebvs_gym/EBVSPick-v0``.
        episodes: episodes per shape; episode ``i`` is reset with ``seed + i``.
        obs_mode: the observations stored: ``features``, ``surfaces``, ``dict`` or ``state``.
        dataset_id: a Minari id ``NAMESPACE/NAME-vN``, or a name `dataset_id_for` maps to one.
        shapes: a shape, ``random``, ``all`` (every shape in turn) or a list of shapes.
        seed: the first episode's seed for every shape.
        config: a preset name, YAML path, mapping or EnvConfig, over the id's defaults.
        surface_size: (width, height) over the config's ``observation.surface_size``.
        max_episode_steps: the time limit; None keeps the id's.
        action_noise: DART: the std of Gaussian noise added to the twist the env executes
            (action units); the dataset keeps the policy's own actions. 0: none.
        data_path: Minari's datasets folder; None: Minari's (``$MINARI_DATASETS_PATH``).
        overwrite: replace a dataset of that id instead of refusing.
        progress: show a progress bar with the running success rate.
        trust_pickle: let the policy's folder load what only unpickling loads, which runs
            any code its author put in it (an old ``NAME_vecnormalize.pkl``; docs/trust.md).

    Raises:
        RecordError: a bad argument, an existing dataset without ``overwrite``, no Minari, a
            policy that needs a pickle without ``trust_pickle``.
    """
    try:
        import h5py  # noqa: F401  (Minari's storage)
        import minari
    except ImportError as exc:
        raise RecordError(f"ebvs-record needs {exc.name}: pip install -e '.[train]'") from None
    if episodes < 1:
        raise RecordError(f"episodes must be at least 1, got {episodes}")
    if max_episode_steps is not None and max_episode_steps < 1:
        raise RecordError(f"max_episode_steps must be at least 1, got {max_episode_steps}")
    if not 0.0 <= action_noise <= 1.0:
        raise RecordError(f"action_noise must be in [0, 1] (action units), got {action_noise}")
    if obs_mode not in OBS_MODES:
        raise RecordError(f"obs mode {obs_mode!r} is not one of {', '.join(OBS_MODES)}")
    if env_id not in ebvs_gym.ENV_IDS:
        raise RecordError(f"env {env_id!r} is not one of {', '.join(ebvs_gym.ENV_IDS)}")
    shape_list = _resolve_shapes(shapes)
    try:
        env_config = load_env_config(config, base=base_config_of(env_id))
        if surface_size is not None:
            env_config = env_config.merged({"observation": {"surface_size": list(surface_size)}})
    except ConfigError as exc:
        raise RecordError(str(exc)) from None
    dataset_id = dataset_id_for(dataset_id)
    policy_mode = _policy_mode(policy_spec, obs_mode)
    # The env gives both views: one mode for both, the other beside "state", else "dict".
    modes = {obs_mode, policy_mode} - {"state"}
    env_mode = modes.pop() if len(modes) == 1 else "dict" if modes else "state"
    # The whole config as a plain dict: over the id's defaults it is itself, and JSON.
    make = functools.partial(
        gym.make, env_id, config=env_config.to_dict(), max_episode_steps=max_episode_steps
    )

    where = data_path if data_path is not None else os.environ.get("MINARI_DATASETS_PATH")
    if where and (problem := unwritable(where)):
        option = "--data-path" if data_path is not None else "$MINARI_DATASETS_PATH"
        raise RecordError(f"{option} {where}: {problem}")
    with datasets_root(data_path) as root:
        if (root / dataset_id).exists() and not overwrite:
            raise RecordError(
                f"dataset {dataset_id} already exists in {root}: pass --overwrite to replace "
                "it, or choose another --out"
            )
        buffers: list[EpisodeBuffer] = []
        results: list[EpisodeResult] = []
        with tqdm(total=len(shape_list) * episodes, unit="ep", disable=not progress) as bar:
            for shape in shape_list:
                made = make(shape=shape, obs_mode=env_mode)
                with _Recorder(made, obs_mode, policy_mode, action_noise) as env:
                    policy = _load_checked(policy_spec, env, trust_pickle)
                    for i in range(episodes):
                        results.append(run_episode(env, policy, seed=seed + i))
                        success = np.mean([r.success for r in results])
                        bar.set_postfix(shape=results[-1].shape, success=f"{success:.0%}")
                        bar.update()
                buffers += env.episodes
        if (root / dataset_id).exists():  # overwrite: only now that the episodes are in hand
            minari.delete_dataset(dataset_id)
        shape = shape_list[0] if len(set(shape_list)) == 1 else "random"
        with make(shape=shape, obs_mode=obs_mode) as shown, warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=_MINARI_NAGS)
            dataset = minari.create_dataset_from_buffers(
                dataset_id,
                buffer=[
                    dataclasses.replace(b, observations=_columns(b.observations)) for b in buffers
                ],
                env=shown,
                eval_env=shown,
                algorithm_name=EXPERT_NAME if is_scripted(policy_spec) else policy_spec,
                author="ebvs-gym (ebvs-record)",
                description=f"{len(buffers)} episodes of --policy {policy_spec} on {env_id} "
                f"(shapes {', '.join(shape_list)}), {obs_mode!r} observations, by ebvs-record",
                requirements=[f"ebvs-gym=={ebvs_gym.__version__}"],
                jpeg_encoding=False,  # events: lossless
            )

    rewards = minari.EpisodeMetadataCallback()  # Minari's rewards_sum, _mean, _std, ...
    dataset.storage.update_episode_metadata(
        {
            **rewards({"rewards": np.asarray(b.rewards)}),
            **{f: getattr(r, "success" if f == "is_success" else f) for f in EPISODE_FIELDS},
        }
        for b, r in zip(buffers, results, strict=True)
    )
    errors = [r.grasp_error_mm for r in results if r.success and np.isfinite(r.grasp_error_mm)]
    made = {  # how the dataset was made (JSON: no NaN)
        "env_id": env_id,
        "obs_mode": obs_mode,
        "policy": policy_spec,
        "policy_obs_mode": policy_mode,
        "shapes": shape_list,
        "episodes_per_shape": episodes,
        "seed": seed,
        "config": str(config) if isinstance(config, (str, Path)) else None,  # preset or YAML
        "surface_size": list(surface_size) if surface_size is not None else None,
        "max_episode_steps": max_episode_steps,
        "action_noise": action_noise,
        "env_config": env_config.to_dict(),
        "success_rate": float(np.mean([r.success for r in results])),
        "mean_grasp_error_mm": float(np.mean(errors)) if errors else None,
    }
    dataset.storage.update_metadata({METADATA_KEY: made})
    return dataset


def build_parser() -> argparse.ArgumentParser:
    """The ``ebvs-record`` command line; its destinations are `record`'s parameters."""
    parser = OneLineParser(
        prog="ebvs-record",
        description=__doc__.split("\n\n")[0],
        epilog=(
            "--shape all: every shape in turn, --episodes each. --out NAME: the Minari id "
            f"{DEFAULT_NAMESPACE}/NAME-v0, unless NAME has its own NAMESPACE/ or -vN. Read it "
            "back with minari.load_dataset; episode_metadata(dataset) in "
            "ebvs_gym.train.record gives every episode's seed, shape and metrics."
        ),
    )
    add = parser.add_argument
    add("--policy", dest="policy_spec", required=True, help=policy_help(SPEC_FORMS))
    add("--env", dest="env_id", required=True, choices=ebvs_gym.ENV_IDS)
    add("--episodes", required=True, type=positive_int, help="episodes per shape")
    add("--obs-mode", required=True, choices=OBS_MODES, help="the observations stored")
    add("--out", dest="dataset_id", metavar="NAME", required=True, help="the dataset's name")
    add(
        "--shape",
        dest="shapes",
        default="random",
        choices=[*shape_choices(), "all"],
        help="the shapes drawn",
    )
    add("--seed", type=int, default=0, help="episode i is reset with seed + i")
    add("--config", help=env_config_help())
    add("--surface-size", type=int, nargs=2, metavar=("W", "H"), help="downsample to W x H")
    add("--max-episode-steps", type=positive_int, help="time limit; None: the env id's")
    add("--action-noise", type=float, default=0.0, metavar="STD",
        help="DART: the env executes the twist plus noise of this std (action units); the "
        "dataset keeps the policy's own actions (0: none)")  # fmt: skip
    add("--data-path", metavar="DIR", help="datasets folder; None: $MINARI_DATASETS_PATH")
    add("--overwrite", action="store_true", help="replace a dataset of that id (else refused)")
    add_trust_pickle_option(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """``ebvs-record``: parse the command line and `record`."""
    parser = build_parser()
    try:
        dataset = record(**vars(parser.parse_args(argv)))
    except (RecordError, UnsupportedShapeError) as exc:  # before any dataset is written
        parser.error(str(exc))
    info = dataset.storage.metadata[METADATA_KEY]
    print(
        f"{dataset.id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps, "
        f"success {info['success_rate']:.0%}, in {dataset.storage.data_path.parent}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
