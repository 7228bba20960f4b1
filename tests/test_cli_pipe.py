"""The command's output piped into a reader that stops early (`cascade-sim ... | head`)."""

import subprocess
import sys

from conftest import MODELS


def test_broken_pipe_is_no_traceback():
    # A reader that closes the pipe after one line: the command must end quietly (exit 141,
    # 128 + SIGPIPE, as a shell tool would), with nothing on stderr.
    cmd = [sys.executable, "-c", "import sys; from cascade_sim.cli import main; sys.exit(main(sys.argv[1:]))",
           "flutter", str(MODELS / "hp1_section.toml"), "--method", "pk"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.readline()
    p.stdout.close()
    err = p.stderr.read().decode()
    # 0 is the race's other outcome: the report (~400 bytes) can reach the pipe before the
    # reader closes it, and then no write fails (measured: 141 in 3 of 3 runs)
    assert p.wait(timeout=120) in (0, 141)
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
