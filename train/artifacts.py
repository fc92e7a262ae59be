"""Model files that load without running code: normalisation as plain arrays, SB3 zips rebuilt.

A pickle runs whatever its author put in it when it is loaded. Two kinds of pickle travel
with an agent trained by Stable-Baselines3:

- SB3's ``VecNormalize.save`` pickles the whole wrapper (``NAME_vecnormalize.pkl``). ebvs-train
  writes the statistics instead as plain arrays, ``NAME_vecnormalize.npz``, read with
  ``np.load(allow_pickle=False)`` (`save_normalization`, `load_normalization`): the observations
  come out normalised to the bit as the pickled wrapper normalised them.
- An SB3 zip keeps its weights as ``*.pth`` files, which SB3 2.9 reads with
  ``torch.load(weights_only=True)`` (tensors only), and its other attributes as JSON in
  ``data``, where what JSON cannot hold (the policy class, the spaces, the schedules, the
  activation function, the last observations) is cloudpickled. `load_model` hands SB3 every
  such entry rebuilt (SB3's ``custom_objects``: an entry given there is never unpickled) from
  what the zip says of it in plain JSON and the env the model is loaded for; an entry it cannot
  rebuild is refused, naming it.

An old ``.pkl``, or a zip entry that cannot be rebuilt, loads only with ``trust_pickle=True``
(``--trust-pickle`` on ebvs-eval, ebvs-compare and ebvs-record). A run folder's pickles turn into
the plain format where they are trusted::

    python -m ebvs_gym.train.artifacts convert runs/NAME --trust-pickle

docs/trust.md says what is trusted where.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import re
import sys
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecEnv, VecNormalize

__all__ = [
    "NORMALIZATION_FORMAT",
    "UntrustedFileError",
    "add_trust_pickle_option",
    "convert",
    "find_normalization",
    "legacy_normalizer_path",
    "load_legacy_normalization",
    "load_model",
    "load_normalization",
    "main",
    "normalizer_path",
    "pickle_refusal",
    "pickled_entries",
    "read_zip_data",
    "rebuild_entries",
    "save_normalization",
    "saved_class",
    "saved_shapes",
]

NORMALIZATION_FORMAT = "ebvs-gym VecNormalize statistics 1"
CONVERT_COMMAND = "python -m ebvs_gym.train.artifacts convert DIR --trust-pickle"
# SB3 keeps these only to go on training; an agent loaded to act does without them.
TRAINING_ONLY = ("_last_obs", "_last_original_obs", "_last_episode_starts", "_last_lstm_states",
                 "ep_info_buffer", "ep_success_buffer", "action_noise")  # fmt: skip
SCHEDULE_TYPE = "<class 'stable_baselines3.common.utils.FloatSchedule'>"
SPACE_FIELDS_IGNORED = (":serialized:", "_np_random", "low_repr", "high_repr")  # lazy or random


class UntrustedFileError(ValueError):
    """A file, or a zip's entry, that only unpickling would load, and it was not trusted."""


def pickle_refusal(what: str) -> UntrustedFileError:
    """The one-line error for ``what`` (a file or a zip's entry) that only a pickle loads."""
    return UntrustedFileError(
        f"{what} loads only by unpickling, which runs any code its author put in it: pass "
        f"--trust-pickle (trust_pickle=True) if you trust where it came from, or convert the "
        f"folder once you do ({CONVERT_COMMAND})"
    )


# -- normalisation statistics ------------------------------------------------------------------
def normalizer_path(model_path: Path, suffix: str = ".npz") -> Path:
    """Where the VecNormalize statistics of a saved model live: ``NAME_vecnormalize.npz``
    beside ``NAME.zip`` (a checkpoint ``model_N_steps.zip``: ``model_vecnormalize_N_steps``,
    SB3's name)."""
    model_path = Path(model_path)
    name = model_path.name
    if name.startswith("model_") and name.endswith("_steps.zip"):
        return model_path.with_name(name.replace("model_", "model_vecnormalize_", 1)[:-4] + suffix)
    return model_path.with_name(f"{model_path.stem}_vecnormalize{suffix}")


def legacy_normalizer_path(model_path: Path) -> Path:
    """Where SB3's pickled VecNormalize of a saved model lies (``NAME_vecnormalize.pkl``)."""
    return normalizer_path(model_path, ".pkl")


def _rms_arrays(prefix: str, rms: Any) -> dict[str, np.ndarray]:
    return {
        f"{prefix}/mean": np.asarray(rms.mean),
        f"{prefix}/var": np.asarray(rms.var),
        f"{prefix}/count": np.asarray(rms.count, dtype=np.float64),
    }


def save_normalization(vec_normalize: VecNormalize, path: str | Path) -> Path:
    """Write ``vec_normalize``'s statistics and settings to ``path`` (an ``.npz``) as plain
    arrays: ``obs_rms/mean|var|count`` (a Dict space: ``obs_rms/KEY/mean|var|count`` for each
    normalised key), ``ret_rms/...``, and 0-d arrays for ``clip_obs``, ``clip_reward``,
    ``gamma``, ``epsilon``, ``norm_obs``, ``norm_reward``. Written whole or not at all."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {"format": np.array(NORMALIZATION_FORMAT)}
    for name in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        arrays[name] = np.array(getattr(vec_normalize, name), dtype=np.float64)
    for name in ("norm_obs", "norm_reward"):
        arrays[name] = np.array(bool(getattr(vec_normalize, name)))
    if vec_normalize.norm_obs_keys is not None:
        arrays["norm_obs_keys"] = np.array(list(vec_normalize.norm_obs_keys), dtype=np.str_)
    obs_rms = getattr(vec_normalize, "obs_rms", None)  # absent where norm_obs was off
    if isinstance(obs_rms, dict):
        arrays["obs_rms_keys"] = np.array(list(obs_rms), dtype=np.str_)
        for key, rms in obs_rms.items():
            arrays.update(_rms_arrays(f"obs_rms/{key}", rms))
    elif obs_rms is not None:
        arrays.update(_rms_arrays("obs_rms", obs_rms))
    arrays.update(_rms_arrays("ret_rms", vec_normalize.ret_rms))
    partial = path.with_name(f".{path.name}.partial")
    with open(partial, "wb") as file:
        np.savez(file, **arrays)  # type: ignore[arg-type]
    os.replace(partial, path)
    return path


def _rms(archive: Any, prefix: str) -> Any:
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    rms = RunningMeanStd(shape=archive[f"{prefix}/mean"].shape)
    rms.mean, rms.var = archive[f"{prefix}/mean"], archive[f"{prefix}/var"]
    rms.count = float(archive[f"{prefix}/count"])
    return rms


def load_normalization(
    path: str | Path, venv: VecEnv | None = None, training: bool = True
) -> VecNormalize:
    """The VecNormalize that `save_normalization` wrote to ``path``, read as plain arrays.

    Args:
        path: an ``.npz`` written by `save_normalization`.
        venv: the vector envs to wrap (to go on training); None: unattached, for its
            ``normalize_obs`` (as SB3's unpickled wrapper is before ``set_venv``).
        training: with ``venv``, whether the statistics go on updating.

    Raises:
        ValueError: ``path`` is no such file (named).
    """
    from stable_baselines3.common.vec_env import VecNormalize

    with np.load(path, allow_pickle=False) as archive:
        files = set(archive.files)
        if "format" not in files or str(archive["format"]) != NORMALIZATION_FORMAT:
            raise ValueError(f"{path} holds no VecNormalize statistics ({NORMALIZATION_FORMAT})")
        settings: dict[str, Any] = {
            name: float(archive[name]) for name in ("clip_obs", "clip_reward", "gamma", "epsilon")
        }
        settings.update({name: bool(archive[name]) for name in ("norm_obs", "norm_reward")})
        keys = archive["norm_obs_keys"].tolist() if "norm_obs_keys" in files else None
        obs_rms: Any = None
        if "obs_rms_keys" in files:
            obs_rms = {key: _rms(archive, f"obs_rms/{key}") for key in archive["obs_rms_keys"]}
        elif "obs_rms/mean" in files:
            obs_rms = _rms(archive, "obs_rms")
        ret_rms = _rms(archive, "ret_rms")
    if venv is None:
        vec_normalize = VecNormalize.__new__(VecNormalize)
        # The state SB3's pickle restores (less the envs, attached by set_venv), set the same way.
        state = {**settings, "norm_obs_keys": keys, "ret_rms": ret_rms, "training": False}
        vec_normalize.__setstate__(state if obs_rms is None else {**state, "obs_rms": obs_rms})
        return vec_normalize
    vec_normalize = VecNormalize(venv, training=training, norm_obs_keys=keys, **settings)
    if obs_rms is not None:
        vec_normalize.obs_rms = obs_rms
    vec_normalize.ret_rms = ret_rms
    return vec_normalize


def load_legacy_normalization(path: str | Path, trust_pickle: bool = False) -> VecNormalize:
    """SB3's pickled VecNormalize at ``path``, unpickled only with ``trust_pickle``.

    Raises:
        UntrustedFileError: without ``trust_pickle``, before the file is opened.
    """
    if not trust_pickle:
        raise pickle_refusal(str(path))
    with open(path, "rb") as file:  # VecNormalize pickles itself without its envs
        return pickle.load(file)


def find_normalization(model_path: str | Path, trust_pickle: bool = False) -> VecNormalize | None:
    """The VecNormalize statistics saved beside a model: its ``.npz``, else (trusted only) its
    old ``.pkl``; None where it has neither.

    Raises:
        UntrustedFileError: only a ``.pkl`` lies beside it and ``trust_pickle`` is off.
    """
    plain, legacy = normalizer_path(Path(model_path)), legacy_normalizer_path(Path(model_path))
    if plain.exists():
        return load_normalization(plain)
    if legacy.exists():
        return load_legacy_normalization(legacy, trust_pickle)
    return None


def _same_normalization(a: VecNormalize, b: VecNormalize, observation: Any) -> str | None:
    """Where two VecNormalize differ (settings, statistics or ``observation`` normalised: bit
    for bit), or None."""
    for name in ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"):
        if getattr(a, name) != getattr(b, name):
            return name
    if a.norm_obs_keys != b.norm_obs_keys:
        return "norm_obs_keys"
    pairs = [("ret_rms", a.ret_rms, b.ret_rms)]
    a_obs, b_obs = getattr(a, "obs_rms", None), getattr(b, "obs_rms", None)
    if isinstance(a_obs, dict) and isinstance(b_obs, dict):
        if list(a_obs) != list(b_obs):
            return "obs_rms keys"
        pairs += [(f"obs_rms[{k}]", a_obs[k], b_obs[k]) for k in a_obs]
    elif (a_obs is None) != (b_obs is None):
        return "obs_rms"
    elif a_obs is not None:
        pairs.append(("obs_rms", a_obs, b_obs))
    for name, x, y in pairs:
        same = [_identical(x.mean, y.mean), _identical(x.var, y.var), x.count == y.count]
        if not all(same):
            return name
    ours, theirs = a.normalize_obs(observation), b.normalize_obs(observation)
    if isinstance(ours, dict):
        return None if all(_identical(ours[k], theirs[k]) for k in ours) else "normalize_obs"
    return None if _identical(ours, theirs) else "normalize_obs"


def _identical(x: Any, y: Any) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


def _probe(vec_normalize: VecNormalize, seed: int = 0) -> Any:
    """Observations of a batch of 8 spread around the statistics' means (and beyond the clip):
    something to normalise that tells two normalisations apart."""
    rng = np.random.default_rng(seed)

    def around(rms: Any) -> np.ndarray:
        std = np.sqrt(rms.var)
        spread = rng.normal(size=(8, *np.shape(rms.mean))) * 3 * vec_normalize.clip_obs
        return (rms.mean + spread * std).astype(np.float32)

    obs_rms = getattr(vec_normalize, "obs_rms", None)
    if isinstance(obs_rms, dict):
        return {key: around(rms) for key, rms in obs_rms.items()}
    return around(obs_rms if obs_rms is not None else vec_normalize.ret_rms)


def convert(
    paths: Iterable[str | Path], trust_pickle: bool = False, keep_pickle: bool = False
) -> list[Path]:
    """Turn every ``*vecnormalize*.pkl`` in ``paths`` (files, or folders searched with their
    subfolders) into the plain ``.npz`` beside it, checked to normalise observations to the
    bit as the pickle did; then remove the pickle unless ``keep_pickle``.

    Returns:
        the ``.npz`` files written.

    Raises:
        UntrustedFileError: without ``trust_pickle`` (nothing is read).
        FileNotFoundError: a path that is not there.
        ValueError: a conversion that would not normalise as its pickle did (nothing removed).
    """
    found: list[Path] = []
    for path in map(Path, paths):
        if not path.exists():
            raise FileNotFoundError(f"{path} does not exist")
        found += [path] if path.is_file() else sorted(path.rglob("*vecnormalize*.pkl"))
    if found and not trust_pickle:
        more = f" and {len(found) - 3} more" if found[3:] else ""
        names = ", ".join(map(str, found[:3])) + more
        raise UntrustedFileError(
            f"converting unpickles {names}, which runs any code their author put in them: "
            "pass --trust-pickle if you trust where they came from"
        )
    written = []
    for pkl in found:
        legacy = load_legacy_normalization(pkl, trust_pickle=True)
        npz = save_normalization(legacy, pkl.with_suffix(".npz"))
        differs = _same_normalization(load_normalization(npz), legacy, _probe(legacy))
        if differs is not None:
            npz.unlink()
            raise ValueError(f"{pkl}: its plain copy differs in {differs}; left as it was")
        if not keep_pickle:
            pkl.unlink()
        written.append(npz)
    return written


# -- SB3 zips ----------------------------------------------------------------------------------
def read_zip_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` of an SB3 zip as it stands: pickled entries left as SB3 wrote them
    (``{":type:": ..., ":serialized:": BASE64, readable fields}``), nothing unpickled.

    Raises:
        ValueError: ``path`` is no zip holding JSON ``data``.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError):  # no zip, no "data", no JSON
        raise ValueError(f"{path} is not a model saved by Stable-Baselines3") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a model saved by Stable-Baselines3")
    return data


def pickled_entries(data: dict[str, Any]) -> list[str]:
    """The entries of an SB3 zip's ``data`` that SB3 would unpickle."""
    return [key for key, item in data.items() if _is_pickled(item)]


def _is_pickled(item: Any) -> bool:
    return isinstance(item, dict) and ":serialized:" in item


def saved_class(item: Any, candidates: Iterable[type]) -> type | None:
    """Which of ``candidates`` a pickled class entry of an SB3 zip is, told from its plain
    fields (its module, and its ``__init__``'s name, else its docstring); None for another."""
    if not _is_pickled(item):
        return None
    module, init = item.get("__module__"), item.get("__init__")
    named = re.match(r"<function ([\w.]+)\.__init__ at ", init) if isinstance(init, str) else None
    same_module = [c for c in dict.fromkeys(candidates) if c.__module__ == module]
    if named is not None:
        matches = [c for c in same_module if c.__qualname__ == named.group(1)]
    else:  # a class inheriting its __init__ says only its docstring
        matches = [c for c in same_module if "__init__" not in vars(c)]
        matches = [c for c in matches if c.__doc__ == item.get("__doc__")]
    return matches[0] if len(matches) == 1 else None


def _describe(space: gym.Space) -> dict[str, Any]:
    """What SB3 writes in plain JSON beside a pickled space (less what is lazy or random)."""
    from stable_baselines3.common.save_util import data_to_json

    return _plain_fields(json.loads(data_to_json({"space": space}))["space"])


def _plain_fields(item: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in item.items() if k not in SPACE_FIELDS_IGNORED}


def saved_shapes(item: Any) -> Any:
    """A pickled space entry's shape as its plain fields tell it (a Dict: by key, read from
    its Boxes' text); None where they do not."""
    if not _is_pickled(item):
        return None
    if isinstance(item.get("_shape"), list):
        return tuple(item["_shape"])
    spaces = item.get("spaces")
    if not isinstance(spaces, str):
        return None
    box = r"'([^']+)': Box\([^()]*?\(((?:\d+, )*\d*,?)\), \w+\)"
    shapes = {key: tuple(int(n) for n in dims.split(",") if n.strip()) for key, dims in
              re.findall(box, spaces)}  # fmt: skip
    return shapes if spaces.count("': ") == len(shapes) else None


def _schedule(item: Any) -> Any:
    """A pickled SB3 FloatSchedule rebuilt from its plain ``value_schedule`` text, or None."""
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

    text = item.get("value_schedule") if _is_pickled(item) else None
    number = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
    if not isinstance(text, str):
        return None
    if constant := re.fullmatch(rf"ConstantSchedule\(val={number}\)", text):
        return FloatSchedule(ConstantSchedule(float(constant.group(1))))
    pattern = rf"LinearSchedule\(start={number}, end={number}, end_fraction={number}\)"
    if linear := re.fullmatch(pattern, text):
        return FloatSchedule(LinearSchedule(*map(float, linear.groups())))
    return None


def _known_classes() -> dict[str, type]:
    """Classes a policy's keyword arguments name, by the text SB3 writes for them."""
    import torch
    from stable_baselines3.common import torch_layers

    classes: list[type] = [getattr(torch.nn, name) for name in
                           ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid",
                            "Identity")]  # fmt: skip
    classes += [torch.optim.Adam, torch.optim.AdamW, torch.optim.RMSprop, torch.optim.SGD]
    classes += [
        c
        for c in vars(torch_layers).values()
        if isinstance(c, type) and issubclass(c, torch_layers.BaseFeaturesExtractor)
    ]
    return {str(c): c for c in classes}


def _policy_kwargs(item: dict[str, Any]) -> tuple[dict[str, Any] | None, str]:
    """A pickled ``policy_kwargs`` rebuilt from its plain fields, or (None, why not)."""
    known = _known_classes()
    kwargs = {}
    for key, value in item.items():
        if key.startswith(":"):
            continue
        if isinstance(value, str) and value in known:
            value = known[value]
        elif isinstance(value, str) and (value[:1] in "<[{(" or key.endswith(("_class", "_fn"))):
            return None, f"its {key} {value} is no class ebvs-gym knows"
        kwargs[key] = value
    return kwargs, ""


def _buffer_classes() -> list[type]:
    import stable_baselines3.common.buffers as buffers
    import stable_baselines3.her.her_replay_buffer as her

    modules: list[Any] = [buffers, her]
    try:
        import sb3_contrib.common.recurrent.buffers as recurrent

        modules.append(recurrent)
    except ImportError:
        pass
    return [
        c
        for module in modules
        for c in vars(module).values()
        if isinstance(c, type) and issubclass(c, buffers.BaseBuffer)
    ]


def rebuild_entries(
    data: dict[str, Any],
    algo: type,
    observation_space: gym.Space,
    action_space: gym.Space,
) -> tuple[dict[str, Any], dict[str, str]]:
    """SB3 ``custom_objects`` for the pickled entries of a zip's ``data``, rebuilt without
    unpickling: the policy class (one of ``algo``'s, told by name), the spaces (``observation_
    space`` and ``action_space``, where the zip's plain description of its own is theirs), the
    policy's keyword arguments (numbers, lists, and the activation, optimiser or feature
    extractor classes SB3 and torch ship), the schedules (constant or linear), the buffer
    classes and train_freq (SB3's, to train; an agent that acts uses neither), and the
    training-only state (empty).

    Returns:
        (the rebuilt entries, {entry: why it cannot be rebuilt} for the rest).
    """
    rebuilt: dict[str, Any] = {}
    refused: dict[str, str] = {}
    given = {"observation_space": observation_space, "action_space": action_space}
    for key in pickled_entries(data):
        item = data[key]
        if key == "policy_class":
            found = saved_class(item, algo.policy_aliases.values())
            if found is None:
                refused[key] = f"it is not one of {algo.__name__}'s policy classes"
            else:
                rebuilt[key] = found
        elif key in given:
            saved, ours = _plain_fields(item), _describe(given[key])
            if saved == ours:
                rebuilt[key] = given[key]
            else:
                refused[key] = f"the zip's is {_short(saved)}, the env's {_short(ours)}"
        elif key == "policy_kwargs":
            kwargs, why = _policy_kwargs(item)
            if kwargs is None:
                refused[key] = why
            else:
                rebuilt[key] = kwargs
        elif item.get(":type:") == SCHEDULE_TYPE:
            schedule = _schedule(item)
            if schedule is None:
                refused[key] = f"it is a schedule other than constant or linear ({item[':type:']})"
            else:
                rebuilt[key] = schedule
        elif key in ("rollout_buffer_class", "replay_buffer_class"):
            rebuilt[key] = saved_class(item, _buffer_classes())  # None: SB3's default
        elif key == "train_freq":  # a TrainFreq, which says nothing in JSON
            import inspect

            default = inspect.signature(algo.__init__).parameters.get(key)
            rebuilt[key] = 1 if default is None else default.default
        elif key in TRAINING_ONLY:
            rebuilt[key] = None
        else:
            refused[key] = f"ebvs-gym does not know how to rebuild it ({item.get(':type:')})"
    return rebuilt, refused


def _short(description: dict[str, Any]) -> str:
    text = ", ".join(f"{k}={v}" for k, v in description.items() if k != ":type:")
    return " ".join(text.split())[:200]


def load_model(
    algo: type,
    path: str | Path,
    observation_space: gym.Space,
    action_space: gym.Space,
    trust_pickle: bool = False,
    custom_objects: dict[str, Any] | None = None,
    device: str = "cpu",
) -> Any:
    """``algo.load(path)`` with nothing in the zip unpickled (see `rebuild_entries`); its
    weights SB3 reads with ``torch.load(weights_only=True)``.

    Args:
        algo: the SB3 algorithm class.
        path: the zip.
        observation_space, action_space: the spaces of the envs the model acts on, as it saw
            them (stacked, goal-conditioned): the zip's own must be these.
        trust_pickle: let SB3 unpickle what cannot be rebuilt (its own ``load``).
        custom_objects: entries to use as given (SB3's ``custom_objects``), over the rebuilt.
        device: the torch device.

    Raises:
        UntrustedFileError: an entry that only unpickling loads, without ``trust_pickle``.
        ValueError: ``path`` is no SB3 zip.
    """
    given = dict(custom_objects or {})
    rebuilt, refused = rebuild_entries(read_zip_data(path), algo, observation_space, action_space)
    refused = {key: why for key, why in refused.items() if key not in given}
    if refused and not trust_pickle:
        key, why = next(iter(refused.items()))
        raise pickle_refusal(f"{path}'s {key} ({why})")
    return algo.load(path, device=device, custom_objects={**rebuilt, **given})


# -- the command line --------------------------------------------------------------------------
def add_trust_pickle_option(parser: argparse.ArgumentParser) -> None:
    """``--trust-pickle``, shared by the programs that load a ``--policy`` (ebvs-eval,
    ebvs-compare, ebvs-record): its value is ``load_policy``'s ``trust_pickle``."""
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also load what only unpickling loads beside a --policy zip (an old "
        "NAME_vecnormalize.pkl, an entry of the zip that cannot be rebuilt): it runs any code "
        "its author put in it, so only for files you trust (docs/trust.md)",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ebvs_gym.train.artifacts convert PATH... --trust-pickle``."""
    parser = argparse.ArgumentParser(
        prog="python -m ebvs_gym.train.artifacts",
        description="Turn pickled model files into plain ones (docs/trust.md).",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    conv = commands.add_parser(
        "convert",
        help="every *vecnormalize*.pkl under PATH into the plain .npz beside it",
        description="Write every *vecnormalize*.pkl under each PATH (a run folder, its "
        "checkpoints included, or one file) as the plain .npz beside it, check that it "
        "normalises observations to the bit as the pickle did, then remove the pickle.",
    )
    conv.add_argument("paths", nargs="+", metavar="PATH", help="a run folder or a .pkl")
    conv.add_argument(
        "--trust-pickle",
        action="store_true",
        help="unpickle the files (it runs any code their author put in them): only yours",
    )
    conv.add_argument("--keep-pickle", action="store_true", help="leave each .pkl in place")
    args = parser.parse_args(argv)
    try:
        written = convert(args.paths, args.trust_pickle, args.keep_pickle)
    except (UntrustedFileError, FileNotFoundError, ValueError) as exc:
        parser.error(str(exc))
    for path in written:
        print(f"wrote {path}")
    if not written:
        print("no *vecnormalize*.pkl found", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
