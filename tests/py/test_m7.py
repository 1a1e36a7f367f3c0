"""The control core on a Cortex-M7 (make cross-m7): the golden-vector replay passes on QEMU's mps2-an500
within each set's stated bound, the door step stays within its instruction budget, the core holds no
static RAM of its own, and the no-heap link rule refuses an object that allocates, naming the symbols."""

import json
import math
import subprocess

from conftest import ROOT


def strict_loads(text):
    """json.loads that refuses NaN and Infinity (the file is strict JSON)."""
    return json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(f"{c} in m7.json")))


M7 = ROOT / "build" / "m7" / "cmake"


def test_golden_vectors_replay_on_the_m7():
    r = subprocess.run(["make", "-s", "cross-m7"], cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    m = strict_loads((ROOT / "out" / "bench" / "m7.json").read_text())
    assert m["pass"]
    sets = m["sets"]
    expected = {
        "libm",
        "fk_jacobian",
        "gmr_init",
        "gmr_cds",
        "lqr_table_init",
        "lqr_gains",
        "impedance_step",
        "door_step",
        "guided_velocity_step",
        "guided_adaptive_step",
        "guided_ilc_step",
        "tank_step",
        "output_chain_step",
        "velocity_law",
        "adaptive_law_step",
        "ilc_law_step",
        "cmac_key_setup",
        "cmac_64_bytes",
        "auth_state_and_command",
    }
    assert set(sets) == expected
    for name, s in sets.items():
        tolerance = math.inf if s["tolerance"] is None else s["tolerance"]  # libm's: no bound, null in strict JSON
        assert s["pass"] and s["max_rel_err"] <= tolerance, name
        exact = "cmac" in name or name.startswith("auth")  # integer work: bit for bit
        bound = None if name == "libm" else 1e-9 if name.startswith("guided") else 0.0 if exact else 1e-12
        assert s["tolerance"] == bound, name  # the bounds the README states
    assert sets["door_step"]["calls"] == 11000 and sets["door_step"]["values"] == 11000 * 11
    assert sets["door_step"]["instructions_max"] <= 48000  # the budget: 10 % of 1 ms at 480 MHz, CPI ~1
    # AES-CMAC: RFC 4493's MAC bit for bit, and a step that verifies one frame's MAC and signs another within budget
    assert sets["cmac_64_bytes"]["bit_identical"] == sets["cmac_64_bytes"]["values"] == 100 * 16
    assert m["cmac_frame_74B_instructions"] == round(sets["cmac_64_bytes"]["instructions_mean"] * 5 / 4)
    assert m["door_step_with_two_macs_instructions"] <= 48000
    # the real thing: a state's tag checked and a command's tag made, every verdict right, worst case within budget
    assert sets["auth_state_and_command"]["bit_identical"] == sets["auth_state_and_command"]["values"] == 200
    assert m["door_step_with_auth_worst_instructions"] <= 48000
    assert sets["lqr_table_init"]["bit_identical"] == sets["lqr_table_init"]["values"] == 2 * 1201
    for law in ("tank_step", "output_chain_step", "velocity_law", "adaptive_law_step", "ilc_law_step"):
        # no libm call and no Eigen kernel inside: the same operations in the same order, bit for bit
        assert sets[law]["bit_identical"] == sets[law]["values"] > 0, law
    assert all(
        v["static_ram_bytes"] == 0 for k, v in m["modules"].items() if not k.startswith("m7_replay")
    )  # state: the caller's


def test_the_m7_link_refuses_the_heap():
    r = subprocess.run(
        ["cmake", "--build", str(M7), "--target", "m7_heap_probe.elf"], capture_output=True, text=True, timeout=600
    )
    assert r.returncode != 0
    assert "undefined reference to `__wrap_malloc'" in r.stdout + r.stderr
    assert "undefined reference to `__wrap__Znwj'" in r.stdout + r.stderr
