"""Structured configs: one grammar for every command line, errors that name the key as typed."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from dataclasses import dataclass, field

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from rasls.config import (
    ConfigError,
    LidarConfig,
    SlamConfig,
    WorldConfig,
    from_mapping,
    require_int,
)
from rasls.env.chain import ChainConfig
from rasls.structured import (
    EXIT_USAGE,
    UsageError,
    build,
    command,
    field_docs,
    help_text,
    parse_command_line,
)


@dataclass
class Inner:
    rate_hz: float = 5.0
    """Scans per second. More words follow."""
    beams: int = 360

    def __post_init__(self) -> None:
        require_int(self, 4, "beams")


@dataclass
class Args:
    out: str = "???"
    """Where to write."""
    names: list[str] = field(default_factory=lambda: ["a"])
    size_m: tuple[float, float] = (16.0, 16.0)
    flag: bool = False
    inner: Inner = field(default_factory=Inner)


def test_overrides_reach_nested_fields_with_their_types() -> None:
    args = parse_command_line(["out=x", "names=[b,c]", "size_m=[20,10]", "flag=true",
                               "inner.rate_hz=2", "inner.beams=90"], Args)
    assert args == Args(out="x", names=["b", "c"], size_m=(20.0, 10.0), flag=True,
                        inner=Inner(rate_hz=2.0, beams=90))
    assert isinstance(args.size_m, tuple) and isinstance(args.inner.rate_hz, float)


@pytest.mark.parametrize(("argv", "message"), [
    (["out=x", "inner.beams=2"], "inner.beams = 2: must be an integer >= 4"),
    (["out=x", "inner.beams=many"], "inner.beams = 'many': must be an integer"),
    (["out=x", "inner.beam=3"], "inner.beam: unknown key; known keys here: beams, rate_hz"),
    (["out=x", "colour=red"], "colour: unknown key; known keys here: flag, inner, names, out"),
    (["out=x", "size_m=[1,a]"], "size_m = [1, 'a']: must be a list of 2 numbers"),
    (["out=x", "inner=3"], "inner = 3: must be a mapping of Inner fields"),
    (["names=[a]"], "out: missing (a value is required)"),
    (["out=x", "out=y"], "key 'out' given twice"),
    (["out"], "'out' is not a key=value override"),
    (["out=x", "+inner.extra=1"], "no +, ++ or ~"),
    (["out=x", "flag=true,false"], "one value per key"),
])
def test_bad_words_are_refused_naming_the_key_as_typed(argv, message) -> None:
    with pytest.raises(UsageError) as err:
        parse_command_line(argv, Args)
    assert message in str(err.value)


def test_build_merges_a_partial_mapping_and_names_keys_below_where() -> None:
    world = build(WorldConfig, {"slam": {"backend": "pose_graph"}, "lidar": {"num_beams": 90}})
    assert world.slam == SlamConfig(backend="pose_graph") and world.lidar.num_beams == 90
    assert world.camera == WorldConfig().camera
    with pytest.raises(ConfigError, match=r"^env\.world\.lidar\.num_beams = 2: must be an "
                                          r"integer >= 4$"):
        build(WorldConfig, {"lidar": {"num_beams": 2}}, "env.world")
    with pytest.raises(ConfigError, match=r"^env\.world\.lidar\.beams: unknown key"):
        build(WorldConfig, {"lidar": {"beams": 10}}, "env.world")
    with pytest.raises(ConfigError, match=r"^env\.world = 5: must be a mapping of WorldConfig"):
        build(WorldConfig, 5, "env.world")
    assert from_mapping(WorldConfig, None) == WorldConfig()


def test_a_dataclass_built_in_python_still_names_its_own_class() -> None:
    with pytest.raises(ConfigError, match=r"^LidarConfig\.num_beams = 2: must be an integer"):
        LidarConfig(num_beams=2)


def test_the_config_dataclasses_serve_as_omegaconf_structured_configs() -> None:
    """Not frozen: OmegaConf merges into them, and the result builds the same config."""
    schema = OmegaConf.structured(WorldConfig)
    merged = OmegaConf.merge(schema, OmegaConf.from_dotlist(["slam.backend=pose_graph"]))
    assert OmegaConf.to_object(merged).slam.backend == "pose_graph"
    chain = OmegaConf.merge(OmegaConf.structured(ChainConfig), {"semantics": False})
    assert build(ChainConfig, chain) == ChainConfig(semantics=False)


@settings(max_examples=25, deadline=None)
@given(beams=st.integers(4, 2000), rate=st.floats(0.1, 50, allow_nan=False),
       noise=st.floats(0, 0.2, allow_nan=False))
def test_command_line_and_mapping_give_the_same_config(beams, rate, noise) -> None:
    words = [f"lidar.num_beams={beams}", f"lidar.rate_hz={rate!r}",
             f"lidar.range_noise_std_m={noise!r}"]
    mapping = {"lidar": {"num_beams": beams, "rate_hz": rate, "range_noise_std_m": noise}}
    from_words = parse_command_line(words, WorldConfig)
    assert from_words == build(WorldConfig, mapping)
    assert from_words.lidar == dataclasses.replace(LidarConfig(), num_beams=beams, rate_hz=rate,
                                                   range_noise_std_m=noise)


def test_help_lists_every_key_with_its_default_and_docstring() -> None:
    text = help_text(Args, "usage: demo")
    lines = {line.split()[0]: line for line in text.splitlines()[3:]}
    assert set(lines) == {"out", "names", "size_m", "flag", "inner.rate_hz", "inner.beams"}
    assert "(required)" in lines["out"] and "Where to write." in lines["out"]
    assert "[16.0,16.0]" in lines["size_m"] and "false" in lines["flag"]
    assert lines["inner.rate_hz"].endswith("Scans per second.")  # the first sentence only
    assert lines["inner.beams"].endswith("(int)")  # no docstring: its type
    assert field_docs(SlamConfig)["loop_min_quality"].startswith("A loop closure is accepted")


def test_a_command_prints_help_and_exits_2_on_a_refused_word(capsys) -> None:
    ran = []

    @command(Args, "demo", "usage: demo out=<dir>")
    def main(args: Args) -> int:
        ran.append(args)
        return 0

    assert main(["--help"]) == 0 and "inner.beams" in capsys.readouterr().out
    assert main(["out=o", "inner.beams=1"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("demo: ") and "inner.beams = 1" in err
    assert main(["out=o"]) == 0 and ran == [Args(out="o")]


@pytest.mark.parametrize("module", ["rasls.evaluate", "rasls.bench", "rasls.report",
                                    "rasls.paired", "rasls.training.compare"])
def test_every_command_lists_its_keys_and_refuses_an_unknown_one_with_2(module, capsys) -> None:
    import importlib

    main = importlib.import_module(module).main
    assert main(["--help"]) == 0 and "Keys (key=value" in capsys.readouterr().out
    assert main(["no_such_key=1"]) == EXIT_USAGE
    assert "no_such_key: unknown key" in capsys.readouterr().err


def test_training_lists_its_keys_and_exits_2_on_a_key_hydra_refuses(tmp_path) -> None:
    helped = subprocess.run([sys.executable, "-m", "rasls.train", "--help"],
                            capture_output=True, text=True, timeout=120)
    assert helped.returncode == 0 and "optim.batch_size" in helped.stdout
    refused = subprocess.run([sys.executable, "-m", "rasls.train", "optim.batch_sise=3",
                              f"out_root={tmp_path}"], capture_output=True, text=True,
                             timeout=120)
    assert refused.returncode == EXIT_USAGE and "optim.batch_sise" in refused.stderr
    assert not any(tmp_path.iterdir())


def test_a_required_path_given_empty_is_refused(capsys) -> None:
    """``runs=`` would otherwise name the current folder."""
    from rasls.report import main as report_main

    assert report_main(["runs="]) == EXIT_USAGE
    assert "runs = '': must not be empty" in capsys.readouterr().err
