"""The ``dhkin demo`` command runs and prints what README says it prints."""

from __future__ import annotations

import pytest

from dhkin_train.cli import main


def test_demo_prints_named_configurations_and_timing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--batch", "200"]) == 0
    out = capsys.readouterr().out
    assert "puma560" in out
    for name in ("shown", "qz"):
        assert f"\n{name}: q = [" in out
    assert "shown: q = [90.0, 0.0, 90.0, 0.0, 0.0, 0.0] deg" in out
    assert out.count("ns per configuration") == 2


def test_cli_requires_a_command() -> None:
    with pytest.raises(SystemExit):
        main([])
