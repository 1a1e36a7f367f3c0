"""LCM's Java tools (lcm-spy, lcm-logplayer-gui) on our data: the build's varimp_lcm.jar holds the Java
classes of every varimp LCM type; a Java program (tests/java/DecodeEach.java) finds each message's class
through lcm-spy's own type database (by fingerprint, scanning the class path as lcm-spy does) and decodes a
message of each, encoded here by the Python types, reading the values back."""

import shutil
import subprocess

from conftest import ROOT
from varimp import ground_truth_t, human_force_t, telemetry_t

JAR = ROOT / "build" / "share" / "varimp" / "java" / "varimp_lcm.jar"


def lcm_jar():
    import pathlib
    import sysconfig

    return pathlib.Path(sysconfig.get_paths()["purelib"]) / "share" / "java" / "lcm.jar"


def test_java_decodes_each_type(tmp_path):
    assert shutil.which("javac") and shutil.which("java"), "a JDK is missing (tools/install-deps.sh installs one)"
    assert JAR.exists(), f"{JAR} missing: make builds it"
    tm = telemetry_t()
    tm.seq, tm.fault_bits = 7, 4
    tm.q_rad = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    gt = ground_truth_t()
    gt.step, gt.door_angle_rad = 11, 0.5
    hf = human_force_t()
    hf.O_F_N, hf.valid_for_ms = [-8.0, 0.0, 0.0], 50
    files = []
    for name, msg in (("tm", tm), ("gt", gt), ("hf", hf)):
        (tmp_path / name).write_bytes(msg.encode())
        files.append(str(tmp_path / name))
    cp = f"{lcm_jar()}:{JAR}"
    subprocess.run(
        ["javac", "-cp", cp, "-d", str(tmp_path), str(ROOT / "tests" / "java" / "DecodeEach.java")], check=True
    )
    r = subprocess.run(
        ["java", "-cp", f"{cp}:{tmp_path}", "DecodeEach", *files], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr
    got = dict(
        line.split("=", 1) for line in r.stdout.splitlines() if "=" in line
    )  # (the type database prints its scan too)
    assert got == {
        "spy[0]": "varimp.telemetry_t",
        "spy[1]": "varimp.ground_truth_t",
        "spy[2]": "varimp.human_force_t",
        "telemetry_t.seq": "7",
        "telemetry_t.q_rad[3]": "0.3",
        "telemetry_t.fault_bits": "4",
        "ground_truth_t.step": "11",
        "ground_truth_t.door_angle_rad": "0.5",
        "human_force_t.O_F_N[0]": "-8.0",
        "human_force_t.valid_for_ms": "50",
    }, got


def test_a_message_of_another_type_is_refused(tmp_path):
    """LCM's fingerprint: telemetry bytes read as a ground truth fail, as lcm-spy would show them undecodable."""
    (tmp_path / "tm").write_bytes(telemetry_t().encode())
    cp = f"{lcm_jar()}:{JAR}"
    subprocess.run(
        ["javac", "-cp", cp, "-d", str(tmp_path), str(ROOT / "tests" / "java" / "DecodeEach.java")], check=True
    )
    r = subprocess.run(
        [
            "java",
            "-cp",
            f"{cp}:{tmp_path}",
            "DecodeEach",
            str(tmp_path / "tm"),
            str(tmp_path / "tm"),
            str(tmp_path / "tm"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode != 0 and "IOException" in r.stderr and "telemetry_t.seq=0" in r.stdout
    assert "spy[1]=varimp.telemetry_t" in r.stdout  # lcm-spy names it by its own fingerprint
