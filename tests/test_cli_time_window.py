"""One time-window form on every command (issue 21): ``--time START:STOP`` in seconds, one parser, one error
format; the old forms (``tlem scale --time START STOP``, ``tlem ik --start/--end``) still taken for one
release, with a one-line note on stderr."""

from __future__ import annotations

import math

import pytest

from tlem.cli import build_parser, join_negative_values, main
from tlem.commands.ik import fit_window
from tlem.commands.run import time_window
from tlem.commands.scale import static_window
from tlem.errors import TlemError
from tlem.pipeline.time_window import parse_time_window


def test_the_one_parser():
    assert parse_time_window("0.5:2.1") == (0.5, 2.1)
    assert parse_time_window(" -1.5 : 2e-1 ") == (-1.5, 0.2)
    assert parse_time_window(None) is None and parse_time_window("") is None
    assert parse_time_window("1.2:", open_ends=True) == (1.2, math.inf)
    assert parse_time_window(":3", open_ends=True) == (-math.inf, 3.0)


@pytest.mark.parametrize("text", ["1", "1:2:3", "a:2", "2:1", "1:1", "nan:2", "1:inf", "1:", ":2", ":", "1 2"])
def test_every_malformed_window_is_one_error_of_one_format(text):
    with pytest.raises(TlemError) as error:
        parse_time_window(text, "--static-time", "session.toml")
    message = str(error.value)
    assert len(message.splitlines()) == 1 and "session.toml" in message
    assert f"--static-time expects START:STOP in seconds with START < STOP, got {text!r}" in message


def test_open_ends_only_where_asked_and_never_both():
    for text in (":", "nan:", ":inf"):
        with pytest.raises(TlemError, match="either may be left empty"):
            parse_time_window(text, open_ends=True)


def test_the_commands_use_it():
    assert time_window("0.6:0.8") == (0.6, 0.8)
    with pytest.raises(TlemError, match="--static-time expects START:STOP"):
        time_window("0.8:0.6", "--static-time")
    assert static_window(["1.0:1.2"]) == (1.0, 1.2)
    with pytest.raises(TlemError, match="--time expects START:STOP"):
        static_window(["1.0", "x"])


def _ik_args(*argv):
    return build_parser().parse_args(join_negative_values(["ik", "t.trc", "--model", "m", "--out", "o", *argv]))


def test_ik_takes_time_and_the_old_start_end_with_a_note(capsys):
    assert fit_window(_ik_args("--time", "0.3:0.9")) == (0.3, 0.9)
    assert fit_window(_ik_args("--time", "-0.5:")) == (-0.5, None)
    assert fit_window(_ik_args("--time", ":0.9")) == (None, 0.9)
    assert fit_window(_ik_args()) == (None, None)
    assert capsys.readouterr().err == ""
    assert fit_window(_ik_args("--start", "0.3", "--end", "0.9")) == (0.3, 0.9)
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "deprecated" in err and "--time START:STOP" in err
    with pytest.raises(TlemError, match="give the window once"):
        fit_window(_ik_args("--time", "0.3:0.9", "--end", "1"))


def test_scale_takes_the_old_two_values_with_a_note(capsys):
    args = build_parser().parse_args(["scale", "s.trc", "--mass", "70", "--out", "o", "--time", "1.0", "1.2"])
    assert static_window(args.time) == (1.0, 1.2)
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "deprecated" in err and "--time START:STOP" in err


@pytest.mark.parametrize("command", [["run"], ["scale"], ["ik"], ["scenario", "run"]])
def test_help_names_the_one_form(command, capsys):
    with pytest.raises(SystemExit):
        main([*command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--time START:STOP" in text and "START:STOP in seconds" in text
    if command == ["ik"]:
        assert "--start START deprecated: use --time START:" in text


def test_a_bad_window_is_one_line_and_exit_2(tmp_path, capsys):
    trial = tmp_path / "walk.trc"
    trial.write_text("not read: the window is checked first\n")
    status = main(["ik", str(trial), "--model", str(tmp_path), "--out", str(tmp_path / "out"), "--time", "2:1"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and "--time expects START:STOP" in err, err
    assert not (tmp_path / "out").exists()


def test_a_downward_vertical_is_an_option_value():
    """`tlem inspect --vertical -y` (the help's sign) was taken by argparse for an option; it is the value now, as
    `--vertical=-y` was, while a following option stays an option."""
    args = build_parser().parse_args(join_negative_values(["inspect", "t.trc", "--vertical", "-y"]))
    assert args.vertical == "-y"
    assert join_negative_values(["inspect", "t.trc", "--vertical", "-y", "--json"])[-2:] == ["--vertical=-y", "--json"]
    assert join_negative_values(["inspect", "t.trc", "--vertical", "--json"]) == [
        "inspect",
        "t.trc",
        "--vertical",
        "--json",
    ]
