"""The programs' run summaries as declared once (tools/varimp_tools/declared/run_summary.toml): a lock-step run
of both programs on a shared-memory bus prints exactly the declared keys with their types, and the reader
refuses a summary that lacks a key, has an undeclared one or a wrong type, naming the program and the key."""

import json
import pathlib
import subprocess
import uuid

import pytest

from varimp_tools import locations, run_summary

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run_pair(tmp_path, *extra, faulty=False):
    shm = f"shm:summary{uuid.uuid4().hex[:8]}"
    bus = f"faulty:drop=0,seed=1:{shm}" if faulty else shm
    scene = tmp_path / "scene.toml"
    scene.write_text('[scene]\nkind = "free"\nduration_s = 0.05\n')
    cmd = {
        "plant": [str(locations.program("varimp_plant")), "--can", bus, "--lockstep", "--scene", str(scene), *extra],
        "ctrl": [
            str(locations.program("varimp_ctrl")),
            "--can",
            bus,
            "--lockstep",
            "--no-lcm",
            "--idle-exit-s",
            "0.5",
            "--damping",
            "5",
            *extra,
        ],
    }
    procs = {k: subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k, c in cmd.items()}
    try:
        out = {k: p.communicate(timeout=60) for k, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        pathlib.Path(f"/dev/shm/varimp-can-{shm[4:]}").unlink(missing_ok=True)
    assert all(p.returncode == 0 for p in procs.values()), {k: o[1] for k, o in out.items()}
    return out["plant"][0], out["ctrl"][0]


AUTH_FIELDS = {"auth_refused", "unauth_stops"}
FAULT_FIELDS = {
    "fault_dropped",
    "fault_errors",
    "fault_busoff",
    "fault_busoff_dropped",
    "fault_reordered",
    "fault_delayed",
}


@pytest.mark.parametrize("extra", [(), ("--profile",), ("--auth-key",), ("faulty",)])
def test_both_programs_print_exactly_the_declared_summary(tmp_path, extra):
    faulty = "faulty" in extra  # a faulty: link (a fault model that does nothing): its counts
    extra = tuple(x for x in extra if x != "faulty")
    if "--auth-key" in extra:  # authenticated frames: the key file both programs take
        key = tmp_path / "key"
        key.write_bytes(bytes(range(16)))
        key.chmod(0o600)
        extra = ("--auth-key", str(key))
    p_out, c_out = run_pair(tmp_path, *extra, faulty=faulty)
    plant, ctrl = run_summary.from_stdout("plant", p_out), run_summary.from_stdout("ctrl", c_out)
    assert plant["steps"] == 50 and plant["commands"] == 50 and ctrl["answered"] == 50 and ctrl["mode"] == "damping"
    optional = (
        ({"phase_us_per_step"} if "--profile" not in extra else set())
        | (AUTH_FIELDS if "--auth-key" not in extra else set())
        | (FAULT_FIELDS if not faulty else set())
    )
    assert set(ctrl) == {f["name"] for f in run_summary.fields("ctrl")} - optional
    assert set(plant) == {f["name"] for f in run_summary.fields("plant")} - optional - {"human_K_N_m", "human_K_v_Ns_m"}
    if "--auth-key" in extra:
        assert plant["auth_refused"] == ctrl["auth_refused"] == plant["unauth_stops"] == 0
    if faulty:
        assert all(plant[k] == ctrl[k] == 0 for k in FAULT_FIELDS)
    if "--profile" in extra:
        assert list(ctrl["phase_us_per_step"]) == ["wait", "accept", "law", "send", "telemetry", "idle"]
        assert list(plant["phase_us_per_step"]) == ["sense", "send", "wait", "ground_truth", "physics"]
    # lock-step: no state period measured, so null (strict JSON), read as None
    assert ctrl["state_period_mean_us"] is None and "NaN" not in c_out


def test_the_reader_names_what_is_wrong():
    ok = {
        f["name"]: (0 if f["type"] == "int" else 0.0 if f["type"] == "number" else "x")
        for f in run_summary.fields("ctrl")
        if not f.get("optional")
    }
    assert run_summary.parse("ctrl", json.dumps(ok))["answered"] == 0
    missing = dict(ok)
    del missing["overruns"]
    with pytest.raises(ValueError, match="varimp_ctrl summary: 'overruns' is missing"):
        run_summary.parse("ctrl", json.dumps(missing))
    with pytest.raises(ValueError, match=r"undeclared keys \['spare'\]"):
        run_summary.parse("ctrl", json.dumps({**ok, "spare": 1}))
    with pytest.raises(ValueError, match="'answered' is 1.5, not an integer"):
        run_summary.parse("ctrl", json.dumps({**ok, "answered": 1.5}))
    with pytest.raises(ValueError, match="varimp_plant summary is not JSON"):
        run_summary.parse("plant", '{"steps": NaN')
    with pytest.raises(ValueError, match="varimp_plant printed no summary"):
        run_summary.from_stdout("plant", "\n")


def test_the_generated_c_is_the_build_s():
    """The build's generated files are what the declaration generates now (no stale or edited copy)."""
    header, source = run_summary.generate_c()
    assert (ROOT / "build/gen/common/run_summary.h").read_text() == header
    assert (ROOT / "build/gen/common/run_summary.c").read_text() == source
