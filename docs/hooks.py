"""MkDocs hooks: the pages generated from the code, so that no list of the site goes stale.

- ``index.md``: the README, its repository links made the site's.
- ``envs/index.md`` and one page per registered id (``ebvs_gym.ENV_IDS``): the id's spaces in
  every obs mode, read from an env made for the purpose, then its class docstring, the manual
  in Gymnasium's section layout.
- ``presets.md``: every preset of ``ebvs_gym.envs.config.preset_names()``, its YAML comment
  header and its keys; the shipped policy and training configs
  (``ebvs_gym.configs.shipped_names``) with their headers.
- ``bench-results.md`` and ``changelog.md``: ``bench/RESULTS.md`` and ``CHANGELOG.md``.

The API reference reads the code statically (Griffe), from ``build/docs-src/ebvs_gym``: a tree
of links laid out as the package installs, since ``ebvs_gym.policies`` and ``ebvs_gym.train``
are the repository's ``policies/`` and ``train/`` (the build's package-dir mapping), which
no search path shows under ``ebvs_gym``. ``mkdocs.yml`` names it in mkdocstrings' ``paths``.

Pages under ``docs/`` link to ``../bench/RESULTS.md`` (so that they read on GitHub too); the
site's copy of it is ``bench-results.md``, and ``on_page_markdown`` rewrites the link.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import re
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parent.parent
SOURCE_TREE = ROOT / "build" / "docs-src"
# The folders the build maps into the package (pyproject.toml, [tool.setuptools] package-dir).
MAPPED = {"policies": "policies", "train": "train", "configs": "configs"}
ENVS_SECTION = "Environments"
OBS_MODES = ("features", "state", "surfaces", "dict")

# Repository paths as pages under docs/ write them -> the site's page for each.
_SITE_LINKS = {
    "../bench/RESULTS.md": "bench-results.md",
    "../CHANGELOG.md": "changelog.md",
    "../README.md": "index.md",
}
# The README's links to repository files -> the site's page for each.
_README_LINKS = {
    "bench/RESULTS.md": "bench-results.md",
    "CHANGELOG.md": "changelog.md",
    "configs/env/)": "presets.md)",
}


def _page_name(env_id: str) -> str:
    return env_id.split("/")[-1]


def _specs() -> dict[str, tuple[str, int]]:
    import ebvs_gym

    return dict(ebvs_gym._ENV_SPECS)


def on_config(config):
    """Lists every registered id's page in the Environments section, after its index."""
    for section in config["nav"]:
        if isinstance(section, dict) and ENVS_SECTION in section:
            pages = section[ENVS_SECTION]
            at = pages.index("envs/index.md") + 1
            entries = [{_page_name(i): f"envs/{_page_name(i)}.md"} for i in _specs()]
            section[ENVS_SECTION] = pages[:at] + entries + pages[at:]
    return config


def on_files(files: Files, config) -> Files:
    """Adds the generated pages."""
    pages = {
        "index.md": _readme(),
        "envs/index.md": _envs_index(),
        "presets.md": _presets(),
        "bench-results.md": (ROOT / "bench" / "RESULTS.md").read_text(),
        "changelog.md": (ROOT / "CHANGELOG.md").read_text(),
    }
    for env_id, (entry_point, _) in _specs().items():
        pages[f"envs/{_page_name(env_id)}.md"] = _env_page(env_id, entry_point)
    for src_uri, content in pages.items():
        files.append(File.generated(config, src_uri, content=content))
    return files


def on_page_markdown(markdown: str, page, config, files) -> str:
    """The links of docs/ pages to repository files, as the site's pages."""
    for target, page_uri in _SITE_LINKS.items():
        markdown = markdown.replace(f"]({target}", f"]({page_uri}")
    return markdown


def _source_tree() -> None:
    """``build/docs-src/ebvs_gym``: links to every entry of ``ebvs_gym/`` and to the mapped
    folders, the package as installed."""
    package = SOURCE_TREE / "ebvs_gym"
    package.mkdir(parents=True, exist_ok=True)
    wanted = {p.name: p for p in (ROOT / "ebvs_gym").iterdir() if p.name != "__pycache__"}
    wanted.update({name: ROOT / folder for name, folder in MAPPED.items()})
    for link in package.iterdir():
        if link.name not in wanted or not link.is_symlink() or link.resolve() != wanted[link.name]:
            link.unlink(missing_ok=True)
    for name, target in wanted.items():
        if not (package / name).is_symlink():
            with contextlib.suppress(FileExistsError):  # another build made it meanwhile
                (package / name).symlink_to(target)


_source_tree()  # before mkdocstrings' handler is made: hooks load with the config


# -- the pages ---------------------------------------------------------------------------------
def _readme() -> str:
    """README.md with its links into docs/ and to repository files made the site's."""
    text = (ROOT / "README.md").read_text()
    text = text.replace("](docs/", "](")
    for target, page_uri in _README_LINKS.items():
        text = text.replace(f"]({target}", f"]({page_uri}")
    return text


def _env_class(entry_point: str) -> type:
    module, _, name = entry_point.partition(":")
    return getattr(importlib.import_module(module), name)


def _spaces(env_id: str) -> dict[str, str]:
    """Each obs mode's observation space, and the action space, of a freshly made env."""
    import gymnasium as gym

    out: dict[str, str] = {}
    for mode in OBS_MODES:
        env = gym.make(env_id, obs_mode=mode)
        try:
            space = env.observation_space
            if isinstance(space, gym.spaces.Dict):
                out[mode] = "Dict(" + ", ".join(f"{k}: {v}" for k, v in space.items()) + ")"
            else:
                out[mode] = str(space)
            out["action"] = str(env.action_space)
            out["period"] = f"{env.unwrapped.config.control_period_s:g}"
        finally:
            env.close()
    return out


def _env_page(env_id: str, entry_point: str) -> str:
    cls = _env_class(entry_point)
    max_steps = _specs()[env_id][1]
    spaces = _spaces(env_id)
    period = float(spaces["period"])
    rows = [
        "| | |",
        "|---|---|",
        f"| Id | `{env_id}` |",
        f"| Class | `{cls.__module__}.{cls.__qualname__}` |",
        f"| Action space | `{spaces['action']}` |",
    ]
    rows += [f'| Observation (`obs_mode="{m}"`) | `{spaces[m]}` |' for m in OBS_MODES]
    rows += [
        f"| Episode length | {max_steps} steps of {period:g} s ({max_steps * period:g} s) |",
        f'| Make | `gym.make("{env_id}", obs_mode="features")` after `import ebvs_gym` |',
    ]
    doc = inspect.cleandoc(cls.__doc__ or "")
    return "\n".join(
        [
            f"# {_page_name(env_id)}",
            "",
            "The table is read from the env itself when the site is built; the rest is the "
            f"class docstring of `{cls.__qualname__}`.",
            "",
            *rows,
            "",
            doc,
            "",
        ]
    )


def _envs_index() -> str:
    lines = [
        "# Environments",
        "",
        "Every id registered by `import ebvs_gym` (`ebvs_gym.ENV_IDS`), as the site was built. "
        "v0 is the paper's task as published; v1 the same scene, sensor, perception and tasks "
        "with the defaults learners need (`configs/env/v1.yaml`).",
        "",
        "| id | action space | observation sizes: features / state | episode length |",
        "|---|---|---|---|",
    ]
    for env_id, (_, max_steps) in _specs().items():
        s = _spaces(env_id)
        name = _page_name(env_id)
        period = float(s["period"])
        sizes = " / ".join(re.search(r"\((\d+),\)", s[m]).group(1) for m in ("features", "state"))
        lines.append(
            f"| [`{env_id}`]({name}.md) | `{s['action']}` | {sizes} | "
            f"{max_steps} steps ({max_steps * period:g} s) |"
        )
    lines += [
        "",
        'Every id takes `obs_mode` (`"surfaces"`, `"features"`, `"dict"`, `"state"`), '
        "`shape`, `reward_mode`, `render_mode`, `config` (a [preset](../presets.md), a YAML "
        "path, a dict or an `EnvConfig`) and `return_events`.",
        "",
    ]
    return "\n".join(lines)


def _header(text: str) -> str:
    """A YAML file's leading comment block, as prose."""
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line[1:].strip())
    return " ".join(lines)


def _presets() -> str:
    from ebvs_gym.configs import config_path

    from ebvs_gym.envs.config import preset_names

    lines = [
        "# Config presets",
        "",
        "The overlays shipped in `configs/env/` (`ebvs_gym.envs.config.preset_names()`, read "
        "when the site was built), each laid over an env's defaults by name: "
        '`gym.make(ID, config="noisy")`, `ebvs-eval --config noisy`, or `env_preset` in a '
        "training config. On a v1 id they are laid over `v1`.",
        "",
        "| preset | what it is |",
        "|---|---|",
    ]
    bodies = []
    for name in preset_names():
        text = config_path("env", name).read_text()
        lines.append(f"| [`{name}`](#{name}) | {_header(text)} |")
        body = "\n".join(line for line in text.splitlines() if not line.startswith("#"))
        bodies += [f"## {name}", "", _header(text), "", "```yaml", body.strip(), "```", ""]
    return "\n".join([*lines, "", *_shipped("policy"), *_shipped("train"), *bodies])


def _shipped(kind: str) -> list[str]:
    """The shipped policy or training configs (``ebvs_gym.configs.shipped_names``), each
    with its comment header."""
    from ebvs_gym.configs import config_path, shipped_names

    title, use = {
        "policy": ("Scripted controller configs", "`--policy ebvs:NAME` (`EBVSPolicyConfig`)"),
        "train": ("Training configs", "`ebvs-train NAME` (`TrainConfig`)"),
    }[kind]
    lines = [f"## {title}", "", f"Shipped in `configs/{kind}/`, run by name as {use}.", ""]
    lines += ["| name | what it is |", "|---|---|"]
    for name in shipped_names(kind):
        lines.append(f"| `{name}` | {_header(config_path(kind, name).read_text())} |")
    return [*lines, ""]
