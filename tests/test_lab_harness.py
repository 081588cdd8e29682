"""The browser tests' JupyterLab server (``tests/browser_harness.py``) ends with the test run that
started it, even when that run is killed: no server or kernel is left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

pytest.importorskip("jupyterlab")

CHILD = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, sys.argv[1])
    import browser_harness as bh
    with bh.Lab([]) as lab:
        print(lab.process.pid, flush=True)
        time.sleep(600)
""")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is dead but not yet reaped by its new parent: it counts as gone.
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split(")")[-1].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_a_killed_test_run_leaves_no_server_behind():
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(Path(__file__).parent)], stdout=subprocess.PIPE, text=True
    )
    server = None
    try:
        server = int(child.stdout.readline())
        assert _alive(server)
        child.send_signal(signal.SIGKILL)  # no __exit__, no finally: only the kernel can stop the server
        child.wait(10)
        deadline = time.monotonic() + 30
        while _alive(server) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _alive(server), f"JupyterLab server {server} outlived the killed test run"
    finally:
        child.kill()
        if server is not None and _alive(server):
            os.killpg(server, signal.SIGKILL)
