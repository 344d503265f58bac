"""The ``key=value`` parser that every RASLS command line uses."""

from __future__ import annotations

import pytest

import rasls.scenes
from rasls.cli import UsageError, parse_key_values, parse_list

DEFAULTS = {"n": 16, "rate": 0.5, "fast": False, "methods": ["frontier"], "out": None,
            "style": "train"}


def parse(*words: str, **options) -> dict:
    return parse_key_values(list(words), DEFAULTS, **options)


def test_no_words_give_the_defaults_as_a_copy() -> None:
    values = parse()
    assert values == DEFAULTS
    assert values is not DEFAULTS
    values["n"] = 3
    assert DEFAULTS["n"] == 16


def test_values_take_their_defaults_types() -> None:
    values = parse("n=-3", "rate=1e-2", "fast=true", "methods=[a, b]", "out=runs/x", "style=val")
    assert values == {"n": -3, "rate": 0.01, "fast": True, "methods": ["a", "b"],
                      "out": "runs/x", "style": "val"}
    assert type(values["n"]) is int and type(values["rate"]) is float
    assert type(values["fast"]) is bool


def test_an_integer_default_takes_no_fraction_and_a_float_takes_an_integer() -> None:
    assert parse("rate=2")["rate"] == 2.0 and type(parse("rate=2")["rate"]) is float
    with pytest.raises(UsageError, match=r"^n='3\.5' is not an integer$"):
        parse("n=3.5")
    with pytest.raises(UsageError, match=r"^rate='fast' is not a number$"):
        parse("rate=fast")


@pytest.mark.parametrize(("word", "expected"), [
    ("fast=true", True), ("fast=True", True), ("fast=1", True),
    ("fast=false", False), ("fast=FALSE", False), ("fast=0", False),
])
def test_bools(word: str, expected: bool) -> None:
    assert parse(word)["fast"] is expected


@pytest.mark.parametrize("word", ["fast=yes", "fast=2", "fast="])
def test_a_bool_takes_only_true_false_1_or_0(word: str) -> None:
    with pytest.raises(UsageError, match="is not true or false"):
        parse(word)


@pytest.mark.parametrize(("text", "expected"), [
    ("[a,b]", ["a", "b"]),
    ("a,b", ["a", "b"]),
    (" [ a , b ,] ", ["a", "b"]),
    ("one", ["one"]),
    ("[]", []),
    ("", []),
])
def test_lists(text: str, expected: list[str]) -> None:
    assert parse_list(text) == expected
    assert parse(f"methods={text}")["methods"] == expected


def test_only_the_first_equals_sign_splits() -> None:
    assert parse("out=a=b")["out"] == "a=b"


def test_unknown_key_is_refused_with_the_known_keys_sorted() -> None:
    with pytest.raises(UsageError) as caught:
        parse("colour=red")
    assert str(caught.value) == ("unknown key 'colour'; known keys: fast, methods, n, out, rate, "
                                 "style")


@pytest.mark.parametrize("words", [("n=3", "n=4"), ("n=3", "n=3"), ("out=a", "rate=1", "out=a")])
def test_a_repeated_key_is_refused_even_with_the_same_value(words: tuple[str, ...]) -> None:
    with pytest.raises(UsageError, match=r"^key '(n|out)' given twice$"):
        parse(*words)


def test_missing_required_keys_are_named_in_order() -> None:
    defaults = {"scene": None, "out": None, "n": 1}
    with pytest.raises(UsageError, match=r"^missing required key\(s\): scene, out$"):
        parse_key_values(["n=2"], defaults, required=("scene", "out"))
    with pytest.raises(UsageError, match=r"^missing required key\(s\): out$"):
        parse_key_values(["scene=a.yaml", "out="], defaults, required=("scene", "out"))
    assert parse_key_values(["out=b", "scene=a"], defaults, required=("scene", "out")) == {
        "scene": "a", "out": "b", "n": 1}


def test_empty_values_are_kept_unless_refused() -> None:
    assert parse("style=")["style"] == ""
    with pytest.raises(UsageError, match=r"^key 'style' has no value$"):
        parse("style=", allow_empty=False)


@pytest.mark.parametrize("word", ["n3", "=3", ""])
def test_a_malformed_word_is_refused(word: str) -> None:
    with pytest.raises(UsageError) as caught:
        parse(word)
    assert str(caught.value) == f"argument {word!r} is not of the form key=value"


def test_an_option_style_word_is_an_unknown_key() -> None:
    with pytest.raises(UsageError, match=r"^unknown key '--n'"):
        parse("--n=3")


def test_usage_error_is_a_value_error_and_the_scenes_command_uses_it() -> None:
    assert issubclass(UsageError, ValueError)
    assert rasls.scenes.UsageError is UsageError


def test_the_scenes_command_prefixes_parser_errors_with_its_name(
        capsys: pytest.CaptureFixture) -> None:
    assert rasls.scenes.main(["render", "scene=a.yaml", "out=b.png", "out=c.png"]) == 2
    assert "error: render: key 'out' given twice" in capsys.readouterr().err
