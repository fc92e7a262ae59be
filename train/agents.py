"""Turning a ``--policy`` argument into something with SB3's ``predict``."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import gymnasium as gym
import numpy as np
from ebvs_gym.train.artifacts import (
    UntrustedFileError,
    find_normalization,
    load_model,
    normalizer_path,
    read_zip_data,
    saved_class,
    saved_shapes,
)

from ebvs_gym.config import ConfigError
from ebvs_gym.envs.config import EnvConfig

if TYPE_CHECKING:
    from ebvs_gym.policies import EBVSPolicyConfig
    from ebvs_gym.train.config import TrainConfig

__all__ = [
    "FrameStack",
    "FrameStackedPolicy",
    "MeanPolicy",
    "NormalizedPolicy",
    "PolicyError",
    "PolicyPredictor",
    "algorithm_class",
    "ensemble_members",
    "is_ensemble",
    "is_scripted",
    "load_policy",
    "normalizer_path",
    "policy_obs_mode",
    "run_agent_view",
    "run_env_config",
    "saved_algorithm",
    "scripted_config",
]

T = TypeVar("T")
Obs = np.ndarray | dict[str, np.ndarray]
MODEL_HINT = "a .zip saved by ebvs-train, e.g. runs/NAME/best_model.zip"
SCRIPTED = "ebvs"  # the scripted controller: "ebvs", or "ebvs:YAML" with its config
ENSEMBLE = "ensemble"  # "ensemble:YAML": the mean action of the trained agents it lists
SPEC_FORMS = (
    "'ebvs', 'ebvs:POLICY.yaml', 'ALGO:PATH' (e.g. ppo:runs/x/best_model.zip) or "
    "'ensemble:MEMBERS.yaml'"
)


class PolicyError(ValueError):
    """A ``--policy`` that names no loadable policy, or one that cannot drive the env."""


class PolicyPredictor(Protocol):
    """Stable-Baselines3's protocol: what `evaluate_policy` and `ebvs-eval` need."""

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]: ...


def algorithm_class(name: str) -> type:
    """An SB3 or sb3-contrib algorithm class by (case-insensitive) name, e.g. "ppo".

    Raises:
        ValueError: no such algorithm.
        ImportError: the training extras are not installed.
    """
    algorithms = _algorithms()
    try:
        return algorithms[name.lower()]
    except KeyError:
        raise ValueError(
            f"unknown algorithm {name!r}; known: {', '.join(sorted(algorithms))}"
        ) from None


def _algorithms() -> dict[str, type]:
    """SB3's and sb3-contrib's algorithm classes by lower-case name."""
    try:
        import sb3_contrib
        import stable_baselines3
    except ImportError as exc:
        raise ImportError("training needs the extras: pip install -e '.[train]'") from exc
    return {
        cls_name.lower(): getattr(module, cls_name)
        for module in (stable_baselines3, sb3_contrib)
        for cls_name in getattr(module, "__all__", [])
        if isinstance(getattr(module, cls_name, None), type)
        and hasattr(getattr(module, cls_name), "learn")
    }


def is_scripted(spec: str) -> bool:
    """Whether ``spec`` names the scripted controller: ``ebvs`` or ``ebvs:POLICY.yaml``."""
    return spec == SCRIPTED or spec.startswith(f"{SCRIPTED}:")


def is_ensemble(spec: str) -> bool:
    """Whether ``spec`` names an ensemble of trained agents: ``ensemble:MEMBERS.yaml``."""
    return spec.startswith(f"{ENSEMBLE}:")


def ensemble_members(spec: str) -> list[str]:
    """The ``ALGO:PATH`` specs an ``ensemble:MEMBERS.yaml`` lists under ``members`` (two or
    more; each PATH relative to the YAML's folder unless absolute).

    Raises:
        PolicyError: no such file, not a mapping with only ``members``, or a member that is not
            ``ALGO:PATH`` (the scripted controller and ensembles are no members).
    """
    import yaml

    path = Path(spec.split(":", 1)[1])
    if not path.is_file():
        raise PolicyError(f"--policy {spec}: no ensemble file at {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise PolicyError(f"--policy {spec}: {path} is not YAML: {exc}") from None
    members = data.get("members") if isinstance(data, dict) else None
    if set(data or {}) != {"members"} or not isinstance(members, list) or len(members) < 2:
        raise PolicyError(
            f"--policy {spec}: {path} must be a mapping with one key, members: a list of two "
            "or more ALGO:PATH agents"
        )
    specs = []
    for member in members:
        if not isinstance(member, str) or ":" not in member:
            raise PolicyError(f"--policy {spec}: member {member!r} is not ALGO:PATH")
        if is_scripted(member) or is_ensemble(member):
            raise PolicyError(f"--policy {spec}: member {member!r} is not a trained agent")
        algo, model = member.split(":", 1)
        specs.append(f"{algo}:{path.parent / model}")
    return specs


def scripted_config(spec: str) -> EBVSPolicyConfig:
    """The controller's gains and speeds: the defaults for ``ebvs``, the YAML's for
    ``ebvs:POLICY.yaml`` (laid over the defaults, e.g. ``configs/policy/exact_pixels.yaml``).

    Raises:
        PolicyError: no such file, or a key or value `EBVSPolicyConfig` refuses (named).
    """
    from ebvs_gym.policies import EBVSPolicyConfig

    if spec == SCRIPTED:
        return EBVSPolicyConfig()
    try:
        return EBVSPolicyConfig.from_yaml(spec.split(":", 1)[1])
    except ConfigError as exc:
        raise PolicyError(f"--policy {spec}: {exc}") from None


def _run_config(spec: str) -> dict[str, Any] | None:
    """The ``config.yaml`` that ebvs-train wrote beside an agent's model (an ensemble's first
    member's: `load_policy` checks that the others' agree), or None."""
    if is_scripted(spec):
        return None
    if is_ensemble(spec):
        return _run_config(ensemble_members(spec)[0])
    _, path = _split(spec)
    run_config = Path(path).parent / "config.yaml"
    if not run_config.exists():
        return None
    import yaml

    try:
        data = yaml.safe_load(run_config.read_text())
    except yaml.YAMLError:
        data = None
    if not isinstance(data, dict):
        raise PolicyError(
            f"--policy {spec}: {run_config} beside the model is not a run's config (a YAML "
            "mapping with obs_mode, as ebvs-train writes it)"
        )
    return data


def _from_run(spec: str, read: Callable[[TrainConfig], T]) -> T | None:
    """``read`` of the TrainConfig of the run beside an agent, or None (the scripted
    controller, or a model with no run beside it).

    Raises:
        PolicyError: as `policy_obs_mode`, or a run config that no longer loads.
    """
    data = _run_config(spec)
    if data is None:
        return None
    from ebvs_gym.train.config import TrainConfig

    try:
        return read(TrainConfig.from_dict(data))
    except ConfigError as exc:
        raise PolicyError(f"--policy {spec}: its run's config.yaml: {exc}") from None


def run_env_config(spec: str) -> EnvConfig | None:
    """The env config a trained agent learned on (its run's ``config.yaml``), or None (the
    scripted controller, or a model with no run beside it): observation sizes, rewards and
    presets an agent expects travel with it.

    Raises:
        PolicyError: as `policy_obs_mode`, or a run config that no longer loads.
    """
    return _from_run(spec, lambda cfg: cfg.resolved_env_config())


def run_agent_view(spec: str, env: gym.Env) -> gym.Env:
    """``env`` as the agent of ``spec`` saw its envs (its run's config.yaml: the dict entries
    it takes, goal-conditioned for HER); ``env`` itself for the scripted controller.

    Raises:
        PolicyError: as `policy_obs_mode`, or a run config that no longer loads.
    """
    view = _from_run(spec, lambda cfg: cfg.agent_view(env))
    return env if view is None else view


def policy_obs_mode(spec: str) -> str | None:
    """The obs mode a policy spec needs: the run's config for agents, "features" for ebvs.

    Raises:
        PolicyError: a spec of none of the forms ``ebvs``, ``ebvs:YAML``, ``ALGO:PATH``, an
            unreadable ``config.yaml`` beside the model.
    """
    if is_scripted(spec):
        return "features"
    data = _run_config(spec)
    return None if data is None else data.get("obs_mode")


def load_policy(spec: str, env: gym.Env, trust_pickle: bool = False) -> PolicyPredictor:
    """The policy named by ``spec``: ``ebvs`` (``ebvs:POLICY.yaml``: with that config),
    ``ALGO:PATH`` (``ppo:runs/x/best_model.zip``) or ``ensemble:MEMBERS.yaml`` (`MeanPolicy`
    of the agents it lists, which must have learnt on the same obs mode and env config).

    An agent whose run stacked frames (``frame_stack`` in its ``config.yaml``) stacks
    ``env``'s observations itself (`FrameStackedPolicy`), before any normalisation. Nothing
    in its folder is unpickled (`ebvs_gym.train.artifacts`): the zip's pickled entries are
    rebuilt from ``env``, the normalisation statistics read from ``NAME_vecnormalize.npz``.

    Args:
        spec: the policy, as ``--policy`` gives it.
        env: the env it acts on, as the agent saw its envs (`run_agent_view`).
        trust_pickle: also load what only unpickling loads, which runs any code its author
            put in it: an old ``NAME_vecnormalize.pkl``, a zip's entry that cannot be rebuilt
            (a custom policy class, a space other than ``env``'s).

    Raises:
        PolicyError: a spec of neither form, an unknown algorithm, no model file, a zip saved
            by another algorithm, a policy whose observations (stacked as its run's were) or
            actions are not ``env``'s, a pickle without ``trust_pickle`` (named, before it is
            opened).
    """
    if is_scripted(spec):
        from ebvs_gym.policies import EBVSPolicy

        obs_mode = env.unwrapped.obs_mode
        if obs_mode not in ("features", "dict"):
            raise PolicyError(
                f"--policy ebvs reads the 'features' observation: use --obs-mode features or "
                f"dict, not {obs_mode}"
            )
        try:
            return EBVSPolicy.from_env(env, scripted_config(spec))
        except ValueError as exc:  # settings this env's controller cannot use together
            raise PolicyError(f"--policy {spec}: {exc}") from None
    if is_ensemble(spec):
        members = ensemble_members(spec)
        policies = [load_policy(m, env, trust_pickle) for m in members]  # each one's errors
        first = _run_config(members[0]) or {}
        for member in members[1:]:
            other = _run_config(member) or {}
            for key in ("obs_mode", "env_id", "env_config", "frame_stack"):
                if other.get(key) != first.get(key):
                    raise PolicyError(
                        f"--policy {spec}: {member} learnt with {key} {other.get(key)!r}, "
                        f"{members[0]} with {first.get(key)!r}: members must see the same env"
                    )
        return MeanPolicy(policies)
    algo_name, path = _split(spec)
    try:
        algo = algorithm_class(algo_name)
    except (ValueError, ImportError) as exc:
        raise PolicyError(f"--policy {spec}: {exc}") from None
    if not Path(path).is_file():
        raise PolicyError(f"no trained model at {path} (from --policy {spec}): give {MODEL_HINT}")
    data = _zip_data(Path(path))
    saved = saved_algorithm(Path(path))
    # Algorithms that share their policy classes (A2C, PPO, TRPO) load each other's zips.
    if saved is not None and set(saved.policy_aliases.values()).isdisjoint(
        algo.policy_aliases.values()
    ):
        raise PolicyError(
            f"{path} was saved by {saved.__name__}, not {algo.__name__}: use --policy "
            f"{saved.__name__.lower()}:{path}"
        )
    n_stack = _from_run(spec, lambda cfg: cfg.frame_stack) or 1
    stacked = _check_spaces(spec, data, env, n_stack)
    # For acting, a HER agent needs no replay buffer (HER's would demand a training env).
    inference = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}
    try:
        normalizer = find_normalization(Path(path), trust_pickle)  # before the zip: cheaper
        model = load_model(
            algo, path, stacked, env.action_space, trust_pickle, custom_objects=inference
        )
    except UntrustedFileError as exc:
        raise PolicyError(f"--policy {spec}: {exc}") from None
    policy = model if normalizer is None else NormalizedPolicy(model, normalizer)
    # VecNormalize's statistics are of stacked observations: stack first, then normalise.
    return policy if n_stack == 1 else FrameStackedPolicy(policy, n_stack, env.observation_space)


def saved_algorithm(path: Path) -> type | None:
    """The algorithm class a Stable-Baselines3 zip was saved by; None for a custom policy class.

    Its policy class names the algorithms that could have saved it; the hyperparameters saved
    with it tell those apart (A2C, PPO, TRPO share theirs; DDPG, a TD3, shows as TD3).

    Nothing is unpickled: the policy class is told by its name, among SB3's and sb3-contrib's.

    Raises:
        PolicyError: ``path`` is no zip holding SB3's ``data``.
    """
    data = _zip_data(path)
    algorithms = _algorithms().values()
    known = [c for cls in algorithms for c in getattr(cls, "policy_aliases", {}).values()]
    policy_class = saved_class(data.get("policy_class"), known)
    candidates = [
        cls
        for cls in algorithms
        if policy_class is not None and policy_class in getattr(cls, "policy_aliases", {}).values()
    ]

    def fit(cls: type) -> tuple[int, int]:  # most saved keys among its arguments, fewest unsaved
        arguments = set(inspect.signature(cls.__init__).parameters)
        return len(arguments & data.keys()), -len(arguments - data.keys())

    return max(candidates, key=fit, default=None)


def _zip_data(path: Path) -> dict[str, Any]:
    """An SB3 zip's JSON ``data``, nothing unpickled (PolicyError for no such zip)."""
    try:
        return read_zip_data(path)
    except ValueError as exc:
        raise PolicyError(f"{exc}: give {MODEL_HINT}") from None


def _check_spaces(spec: str, data: dict[str, Any], env: gym.Env, n_stack: int) -> gym.Space:
    """The observation space a model saved with ``data`` takes from ``env`` (``n_stack`` of
    its observations stacked); PolicyError where the shapes the zip says it takes are not
    those, or its actions not ``env``'s."""
    stacked = env.observation_space
    if n_stack > 1:
        stacked = FrameStack(stacked, n_stack).observation_space
    for kind, takes, given in (
        ("observations", data.get("observation_space"), stacked),
        ("actions", data.get("action_space"), env.action_space),
    ):
        shapes = saved_shapes(takes)
        if shapes is not None and shapes != _shapes(given):
            frames = f" ({n_stack} stacked, its run's frame_stack)" if n_stack > 1 else ""
            raise PolicyError(
                f"--policy {spec} takes {kind} of shape {shapes} but "
                f"{getattr(env.spec, 'id', 'the env')} in obs mode {env.unwrapped.obs_mode} "
                f"has {_shapes(given)}{frames}: use the --env, --obs-mode and --config it was "
                f"trained with{_stack_hint(shapes, env.observation_space, n_stack)}"
            )
    return stacked


def _stack_hint(takes: Any, given: gym.Space, n_stack: int) -> str:
    """Where ``takes`` (a shape) is the Box ``given``'s stacked other than ``n_stack`` times,
    the frame_stack the run's config.yaml must say; else nothing."""
    if not (isinstance(takes, tuple) and isinstance(given, gym.spaces.Box)):
        return ""
    frames = int(np.prod(takes)) // max(int(np.prod(given.shape)), 1)
    if frames in (0, n_stack) or FrameStack(given, frames).observation_space.shape != takes:
        return ""
    return (
        f"; it takes {frames} stacked observations: the run's config.yaml beside the model must "
        f"say frame_stack: {frames} (it gives {n_stack}; no config.yaml gives 1)"
    )


def _shapes(space: gym.Space) -> Any:
    """A space's shape, or a Dict space's shapes by key."""
    if isinstance(space, gym.spaces.Dict):
        return {key: _shapes(sub) for key, sub in space.spaces.items()}
    return space.shape


class _ObservationPolicy:
    """A policy fed observations after ``view`` of them (SB3's PolicyPredictor protocol)."""

    def __init__(self, policy: PolicyPredictor):
        self.policy = policy

    def view(self, observation: Obs, episode_start: np.ndarray | None) -> Obs:
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        seen = self.view(observation, episode_start)
        return self.policy.predict(seen, state, episode_start, deterministic)


class MeanPolicy:
    """The mean of several policies' actions (SB3's PolicyPredictor protocol): an ensemble of
    agents cloned alike with different seeds averages out where each one errs alone. The
    members act on the observation alone (a recurrent member's state is not kept)."""

    def __init__(self, policies: list[PolicyPredictor]):
        self.policies = policies

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        actions = [
            p.predict(observation, None, episode_start, deterministic)[0] for p in self.policies
        ]
        return np.mean(actions, axis=0, dtype=np.float64).astype(actions[0].dtype), None


class NormalizedPolicy(_ObservationPolicy):
    """A trained model that sees observations as its training envs' VecNormalize showed them."""

    def __init__(self, model: Any, normalizer: Any):
        super().__init__(model)
        self.model, self.normalizer = model, normalizer

    def view(self, observation: Obs, episode_start: np.ndarray | None) -> Obs:
        return self.normalizer.normalize_obs(observation)


class FrameStack:
    """One env's observations stacked as SB3's VecFrameStack stacks them (its
    StackedObservations): the last ``n_stack`` of an episode, the newest last (images along
    their channels), zeros before the episode's first; a Dict space entry by entry."""

    def __init__(self, observation_space: gym.Space, n_stack: int):
        from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

        self.n_stack = n_stack
        self._stacked = StackedObservations(1, n_stack, observation_space)
        self.observation_space = self._stacked.stacked_observation_space  # what it returns

    def __call__(self, observation: Obs, episode_start: bool) -> Obs:
        """``observation`` stacked with the episode's previous ones (a new array)."""
        batch = _map(lambda x: np.asarray(x)[None], observation)  # one env's batch
        if episode_start:
            stacked = self._stacked.reset(batch)
        else:
            stacked, _ = self._stacked.update(batch, np.zeros(1, dtype=bool), [{}])
        return _map(lambda x: x[0].copy(), stacked)


class FrameStackedPolicy(_ObservationPolicy):
    """A policy trained on stacked observations (ebvs-train's ``frame_stack``), fed one env's
    as they come: it stacks them as VecFrameStack did, anew at every ``episode_start``."""

    def __init__(self, policy: PolicyPredictor, n_stack: int, observation_space: gym.Space):
        super().__init__(policy)
        self.stack = FrameStack(observation_space, n_stack)

    def view(self, observation: Obs, episode_start: np.ndarray | None) -> Obs:
        if episode_start is None:
            raise PolicyError(
                "a frame-stacked policy needs episode_start to know where episodes begin"
            )
        return self.stack(observation, bool(episode_start[0]))


def _map(fn: Callable[[np.ndarray], np.ndarray], observation: Obs) -> Obs:
    """``fn`` of an observation, entry by entry for a dict one."""
    if isinstance(observation, dict):
        return {key: fn(value) for key, value in observation.items()}
    return fn(observation)


def _split(spec: str) -> tuple[str, str]:
    """``ALGO:PATH`` -> (ALGO, PATH).

    Raises:
        PolicyError: no colon in ``spec``.
    """
    if ":" not in spec:
        raise PolicyError(f"--policy {spec!r} must be {SPEC_FORMS}")
    algo, path = spec.split(":", 1)
    return algo, path
