"""The push tool refuses bad input before it touches a bus: CSV profiles naming file and line, forces out
of range, rates out of range."""

import subprocess
import sys

import pytest

from conftest import ROOT


def push(*args):
    return subprocess.run(
        [sys.executable, "-m", "varimp_tools.push", "--interface", "udp_multicast", *args],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT / "tools"), "PATH": "/usr/bin:/bin"},
        timeout=30,
    )


@pytest.mark.parametrize(
    "rows,message",
    [
        ("t_s,fx_N,fy_N,fz_N\n0,1,2\n", ":2: need t_s, fx_N, fy_N, fz_N"),
        ("t_s,fx_N,fy_N,fz_N\n0,1,2,x\n", ":2: not a number"),
        ("t_s,fx_N,fy_N,fz_N\n0,1,2,3\n0,1,2,3\n", ":3: time must increase"),
        ("t_s,fx_N,fy_N,fz_N\n0,nan,2,3\n", ":2: non-finite value"),
        ("t_s,fx_N,fy_N,fz_N\n", "no samples"),
        ("t_s,fx_N,fy_N,fz_N\n0,1,2,3\n1,1,900,3\n", ":3: need 0 <= t_s <= 3600 and |force| <= 500 N per axis"),
    ],
)
def test_bad_csv_profiles_are_refused(rows, message, tmp_path):
    path = tmp_path / "profile.csv"
    path.write_text(rows)
    out = push("csv", str(path))
    assert out.returncode == 1 and str(path) in out.stderr and message in out.stderr, out.stderr


def test_out_of_range_arguments_are_refused_with_usage():
    out = push("constant", "--force", "0", "900", "0")
    assert out.returncode == 2 and "|force| <= 500 N" in out.stderr and out.stderr.startswith("usage:")
    out = push("--rate-hz", "5000", "constant", "--force", "0", "1", "0")
    assert out.returncode == 2 and "--rate-hz must be in [1, 1000]" in out.stderr


def bare(*args):
    """The tool as a user starts it: the installed console script, nothing set in the environment."""
    return subprocess.run(
        [str(ROOT / ".venv" / "bin" / "varimp-push"), *args],
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin"},
        timeout=30,
    )


def test_the_bus_is_named_as_the_c_programs_name_it():
    from varimp_tools import protocol

    assert protocol.parse_can_uri("socketcan:vcan0") == ("socketcan", "vcan0", None, None)
    assert protocol.parse_can_uri("udpmc:239.74.163.2:43113") == ("udp_multicast", "239.74.163.2", 43113, 1)
    assert protocol.parse_can_uri("udpmc:239.74.163.2:43113:0") == ("udp_multicast", "239.74.163.2", 43113, 0)
    for bad in (
        "vcan0",
        "socketcan:",
        "udpmc:239.74.163.2",
        "udpmc:239.74.163.2:99999",
        "tcp:x",
        "udpmc:239.74.163.2:43113:256",
        "udpmc:239.74.163.2:43113:-1",
        "udpmc:239.74.163.2:43113:1:2",
    ):
        with pytest.raises(ValueError, match="socketcan:IFACE"):
            protocol.parse_can_uri(bad)
    out = bare("--can", "udpmc:239.74.163.2", "constant", "--force", "0", "1", "0")
    assert out.returncode == 2 and "udpmc:GROUP:PORT" in out.stderr and out.stderr.startswith("usage:")
    out = bare("--can", "socketcan:vcan0", "--interface", "socketcan", "constant", "--force", "0", "1", "0")
    assert out.returncode == 2 and "give one form" in out.stderr
    # a bus that cannot be opened (no such interface): exit 1 naming it, after the arguments were accepted
    out = bare("--can", "socketcan:novcan9", "constant", "--force", "0", "1", "0", "--duration-s", "0.1")
    assert out.returncode == 1 and "novcan9" in out.stderr


def test_version_and_help_from_a_bare_shell():
    from varimp_tools import __version__

    out = bare("--version")
    assert out.returncode == 0 and __version__ in out.stdout
    assert (ROOT / "tools" / "VERSION").read_text().strip() == __version__
