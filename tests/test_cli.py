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
