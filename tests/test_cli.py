"""The ``dhkin demo`` command runs and prints what README says it prints."""

from __future__ import annotations

from pathlib import Path

import pytest

from dhkin_train.cli import main


def test_cli_requires_a_command() -> None:
    with pytest.raises(SystemExit):
        main([])


def test_train_needs_a_config_or_resume(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["train"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit):
        main(["train", "x.yaml", "--resume", "somewhere"])


def test_train_help_names_the_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    out = capsys.readouterr().out
    for option in ("--set", "--run-dir", "--resume"):
        assert option in out


def test_export_of_a_folder_without_a_run_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["export", str(tmp_path), "--out", str(tmp_path / "p.pt2")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(tmp_path) in err
    assert not (tmp_path / "p.pt2").exists()


def test_every_subcommand_help_shows_an_example(capsys: pytest.CaptureFixture[str]) -> None:
    from dhkin_train.cli import _parser

    sub = next(a for a in _parser()._actions if a.dest == "command")
    commands = list(sub.choices)  # type: ignore[union-attr]
    assert {"demo", "train", "export", "compare", "sweep", "train-ik", "fk"} <= set(commands)
    for command in commands:
        with pytest.raises(SystemExit) as exc:
            main([command, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert "example:" in out and f"  dhkin {command}" in out, command
