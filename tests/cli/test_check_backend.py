"""``safeland check-backend``: episodes through a loopback engine, clear errors otherwise."""

import socket
from pathlib import Path

import pytest

from safeland.cli import main

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize("settings", ["unrealcv/cpptest.yaml", "airsim/multirotor.yaml"])
def test_loopback_episode(settings, capsys):
    assert main(["check-backend", str(CONFIGS / settings), "--loopback", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    assert "loopback" in out and "episode 1: " in out and "1 connection(s) opened" in out


def test_unreachable_engine_exits_2_naming_host_and_port(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    path = tmp_path / "s.yaml"
    path.write_text(f"backend: unrealcv\nport: {port}\ntimeout: 0.2\nattempts: 2\nbackoff: 0\n")
    assert main(["check-backend", str(path)]) == 2
    assert f"unrealcv backend at 127.0.0.1:{port}" in capsys.readouterr().err


def test_bad_settings_file_exits_2(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("backend: gazebo\n")
    assert main(["check-backend", str(path)]) == 2
    assert "backend must be one of ['airsim', 'unrealcv']" in capsys.readouterr().err
