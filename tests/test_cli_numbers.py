"""Number options take ASCII digits only and are bounded before conversion; the parser's
messages name the command once and quote at most 40 characters of an argument
(docs/reliability.md, "Input limits")."""

from __future__ import annotations

import argparse

import pytest

from ptinto_opt.cli import main
from ptinto_opt.cli.options import finite_float, integer
from ptinto_opt.input_limits import MAX_PACES


def _error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("text", ["\u0661\u0660", "1_0", "\uff12", " 3", "3.0", "0x10", ""])
def test_integer_options_take_ascii_digits_only(text):
    with pytest.raises(argparse.ArgumentTypeError, match="not an integer"):
        integer(1, 10)(text)


@pytest.mark.parametrize("text", ["3_0", "\u0663", "\uff13.5", "1e", "", "--3"])
def test_float_options_take_ascii_decimals_only(text):
    with pytest.raises(argparse.ArgumentTypeError, match="not a number"):
        finite_float(text)


@pytest.mark.parametrize("text", ["nan", "-Infinity", "inf", "1e999"])
def test_float_options_refuse_non_finite_values(text):
    with pytest.raises(argparse.ArgumentTypeError, match="not a finite number"):
        finite_float(text)


def test_numbers_in_range_are_read_as_before():
    assert integer(1, MAX_PACES)("+0007") == 7
    assert integer(0, 5)("-0") == 0
    assert integer(1, MAX_PACES)(str(MAX_PACES)) == MAX_PACES
    assert [finite_float(t) for t in ("3", "-2.5", ".5", "1e3", "+4.", "30")] == [
        3.0, -2.5, 0.5, 1000.0, 4.0, 30.0]


@pytest.mark.parametrize("text", [str(MAX_PACES + 1), "0", "-1", "1" * 5000, "-" + "9" * 5000])
def test_an_integer_beyond_its_range_names_the_range_whatever_its_length(text):
    with pytest.raises(argparse.ArgumentTypeError,
                       match=f"^must be from 1 to {MAX_PACES}, got ") as err:
        integer(1, MAX_PACES)(text)
    assert len(str(err.value)) < 120


@pytest.mark.parametrize("argv, pattern", [
    (["--paces", "\u0661\u0660"], "baseline: argument --paces: not an integer (ASCII digits)"),
    (["--goal-x-m", "3_0"], "baseline: argument --goal-x-m: not a number (ASCII digits): "
                            "'3_0'"),
    (["--paces", "1" * 5000], "--paces: must be from 1 to 1000000, got '1111111111111111111"
                              "111111111111111111111'... (5000 characters)"),
    (["--start-x-m", "x" * 5000], "(5000 characters)"),
    (["--payload-at-m", "1," * 2500], "(5000 characters)"),
])
def test_bad_numbers_are_one_short_line(tmp_path, capsys, argv, pattern):
    out = tmp_path / "out"
    assert main(["baseline", "--terrain", "flat", "--out", str(out), "--quiet", *argv]) == 2
    line = _error_line(capsys)
    assert pattern in line and len(line) < 250, line
    assert not out.exists()


@pytest.mark.parametrize("argv", [["view", "t.csv", "--terrain", "flat", "--out", "v.png",
                                   "--pace", "\u0663"],
                                  ["show", "t.csv", "--terrain", "flat", "--out", "v.html",
                                   "--max-frames", "1_000"],
                                  ["animate", "t.csv", "--terrain", "flat", "--out", "a.gif",
                                   "--fps", "\uff15"],
                                  ["sweep", "--family", "random", "--values", "5", "--out",
                                   "s", "--seeds", "2_0"],
                                  ["sweep", "--family", "random", "--values", "5", "--out",
                                   "s", "--jobs", "\u0662"]])
def test_every_integer_option_refuses_non_ascii_digits_and_underscores(tmp_path, capsys,
                                                                       monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert "not an integer (ASCII digits)" in _error_line(capsys)
    assert not any(tmp_path.iterdir())


def test_an_unknown_command_names_the_program_once(capsys):
    assert main(["frob"]) == 2
    line = _error_line(capsys)
    assert line.startswith("ptinto-opt: error: argument command: invalid choice: 'frob'")
    assert line.count("ptinto-opt") == 2 and line.endswith("(see ptinto-opt --help)"), line


def test_long_arguments_in_argparse_s_own_messages_are_quoted_shortened(capsys):
    assert main(["y" * 5000]) == 2
    assert "invalid choice: 'yyyy" in (line := _error_line(capsys))
    assert "(5000 characters)" in line and len(line) < 300
    assert main(["check", "t.csv", "--terrain", "flat", "--bogus", "z" * 5000]) == 2
    line = _error_line(capsys)
    assert "unrecognized arguments: --bogus 'zzzz" in line and len(line) < 200, line


def test_a_5000_digit_sweep_value_is_the_height_limit(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--family", "step-up", "--values", "5," + "1" * 5000, "--out",
                 str(out), "--quiet"]) == 2
    line = _error_line(capsys)
    assert "(5000 characters) cm is beyond the limit of 10000 cm" in line and len(line) < 200
    assert not out.exists()
