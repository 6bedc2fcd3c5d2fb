"""Progress of long work (issue 12): a bar with an ETA on a terminal, nothing when standard
error is not one (logs, pipes, CI)."""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios

from symbio.progress import bar, shown


def _with_terminal(*args: str) -> str:
    """Run the command with standard error on a pseudo-terminal; return what it showed."""
    leader, follower = pty.openpty()
    # a terminal 100 columns wide (a fresh pseudo-terminal has none: tqdm would draw nothing)
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
    done = subprocess.Popen([sys.executable, "-m", "symbio.cli", *args],
                            stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    out = b""
    while True:
        try:
            chunk = os.read(leader, 65536)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    assert done.wait(timeout=600) == 0
    os.close(leader)
    return out.decode("utf-8", "replace")


def test_no_bar_without_a_terminal(capsys):
    assert not shown()  # pytest captures standard error
    with bar(10, "x") as b:
        b.update(10)
    assert capsys.readouterr().err == ""
    done = subprocess.run([sys.executable, "-m", "symbio.cli", "solve", "upper_limb"],
                          capture_output=True, text=True)
    assert done.returncode == 0 and done.stderr == ""


def test_a_bar_with_an_eta_on_a_terminal():
    # a long solve: IPOPT frame by frame (the default for p = 3, Newton, takes milliseconds)
    long = ("solve", "upper_limb", "--cost", "stress", "--p", "3", "--solver", "ipopt")
    shownd = _with_terminal(*long)
    assert "static optimization" in shownd and "frame" in shownd
    assert "<" in shownd  # tqdm's elapsed<remaining
    quiet = _with_terminal(*long, "-q")
    assert "static optimization" not in quiet
