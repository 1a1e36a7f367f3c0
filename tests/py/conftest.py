import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "tests"))


def assert_refused(run, path, text, message):
    """Writes text to path, runs run(path): exit 1, nothing on stdout, stderr naming the file and saying message."""
    path.write_text(text)
    out = run(path)
    assert out.returncode == 1 and out.stdout == "", out
    assert str(path) in out.stderr and message in out.stderr, out.stderr
