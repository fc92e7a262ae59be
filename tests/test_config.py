"""The configuration base: YAML in, typed frozen dataclasses out, errors that name the key."""

from dataclasses import dataclass, field

import pytest

from ebvs_gym.config import Config, ConfigError, bounds, choices


@dataclass(frozen=True)
class Inner(Config):
    rate_hz: float = field(default=0.2, metadata=bounds(0.0, 1.0))
    size: tuple[int, int] = (240, 180)
    mode: str = field(default="a", metadata=choices("a", "b"))


@dataclass(frozen=True)
class Outer(Config):
    inner: Inner = field(default_factory=Inner)
    count: int = 3
    flag: bool = False


def test_nested_mapping_builds_typed_values():
    cfg = Outer.from_dict({"inner": {"rate_hz": 1, "size": [64, 48]}, "count": 5})
    assert cfg.inner.rate_hz == 1.0 and isinstance(cfg.inner.rate_hz, float)
    assert cfg.inner.size == (64, 48)
    assert cfg.count == 5


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"inner": {"rate": 1}}, r"unknown key\(s\) 'rate' in Outer.inner"),
        ({"inner": {"rate_hz": 2.0}}, r"Outer.inner.rate_hz=2.0 is outside \[0.0, 1.0\]"),
        ({"inner": {"rate_hz": float("nan")}}, r"rate_hz must be finite"),
        ({"count": 1.5}, r"Outer.count must be an integer"),
        ({"flag": "yes"}, r"Outer.flag must be true or false"),
        ({"inner": {"mode": "c"}}, r"mode='c' is not one of a, b"),
        ({"inner": {"size": [1]}}, r"Outer.inner.size needs 2 values, got 1"),
        ({"inner": 3}, r"Outer.inner must be a mapping"),
    ],
)
def test_bad_values_name_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        Outer.from_dict(data)


def test_yaml_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("inner: {rate_hz: [1,\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml is not valid YAML"):
        Outer.from_yaml(bad)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("inner:\n  colour: red\n")
    with pytest.raises(ConfigError, match=r"'colour' in .*unknown.yaml.inner"):
        Outer.from_yaml(unknown)
    with pytest.raises(ConfigError, match="does not exist"):
        Outer.from_yaml(tmp_path / "missing.yaml")


def test_merged_overlays_and_round_trips():
    cfg = Outer().merged({"inner": {"mode": "b"}})
    assert cfg.inner == Inner(mode="b")
    assert Outer.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError):
        cfg.replace(count="many")


def test_a_section_named_by_its_preset_is_that_preset():
    from ebvs_gym.camera import DVSConfig
    from ebvs_gym.envs.config import load_env_config

    assert load_env_config("noisy").dvs == DVSConfig.preset("noisy")  # the YAML names it
    assert load_env_config({"dvs": "clean"}).dvs == DVSConfig.preset("clean")
    cfg = load_env_config({"dvs": "noisy"}).merged({"dvs": {"leak_rate_hz": 0.0}})
    assert cfg.dvs == DVSConfig.preset("noisy").replace(leak_rate_hz=0.0)  # then laid over
    with pytest.raises(ConfigError, match=r"EnvConfig.dvs: unknown DVS preset 'loud'"):
        load_env_config({"dvs": "loud"})
    with pytest.raises(ConfigError, match=r"Outer.inner must be a mapping"):
        Outer.from_dict({"inner": "fast"})  # a section without presets


def test_the_nominal_object_height_is_the_middle_of_the_drawn_range():
    """The robot's prior, read by the env's depth, the controller's geometry and the goal view."""
    from ebvs_gym.envs.config import TaskConfig

    assert TaskConfig(height_range_m=(0.03, 0.07)).nominal_height_m == pytest.approx(0.05)
    assert TaskConfig(height_range_m=(0.02, 0.02)).nominal_height_m == 0.02


def test_presets_joined_by_plus_are_laid_in_turn_left_to_right(tmp_path):
    from ebvs_gym.envs.config import load_env_config

    composed = load_env_config("dim+noisy", base="v1")
    by_hand = load_env_config("noisy", base=load_env_config("dim", base="v1"))
    assert composed == by_hand
    assert composed.scene.render.light_diffuse == 0.2 and composed.dvs.leak_rate_hz > 0
    # The later one wins where both set a key: a file that dims further, after dim and before.
    dimmer = tmp_path / "dimmer.yaml"
    dimmer.write_text("scene:\n  render: {light_diffuse: 0.1}\n")
    assert load_env_config(f"dim+{dimmer}").scene.render.light_diffuse == 0.1
    assert load_env_config(f"{dimmer}+dim").scene.render.light_diffuse == 0.2
    plus_file = tmp_path / "a+b.yaml"  # a file whose name holds a + is that file
    plus_file.write_text("control_period_s: 0.04\n")
    assert load_env_config(str(plus_file)).control_period_s == 0.04
    with pytest.raises(ConfigError, match=r"config='dim\+\+noisy': an empty name between"):
        load_env_config("dim++noisy")
    with pytest.raises(ConfigError, match=r"config='shiny' is neither a YAML file nor a preset"):
        load_env_config("dim+shiny")
