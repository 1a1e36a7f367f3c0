"""Runs the Cortex-M7 golden-vector replay on QEMU and writes out/bench/m7.json (make cross-m7).

    python tests/m7/run_m7.py BUILD_DIR OUT.json

BUILD_DIR is the M7 CMake build (firmware/targets/m7). The replay's JSON lines (semihosting) give per set:
values compared, bit-identical ones, the largest relative error (sent as a double's bits), the stack
high-water mark and SysTick ticks, which under -icount shift=0 (one instruction per virtual nanosecond)
count instructions at the ratio the target measures on a loop of known length. Flash and RAM per module
come from arm-none-eabi-size on each module's library (text + data: flash; data + bss: static RAM; every
function, before the link drops unused ones); the state the integrator allocates (statically) is sizeof
of the core's state structs on the target.
Exit status 1 if QEMU or any set fails."""

import json
import pathlib
import struct
import subprocess
import sys

from varimp_tools import strict_json

QEMU = [
    "qemu-system-arm",
    "-M",
    "mps2-an500",
    "-nographic",
    "-monitor",
    "none",
    "-serial",
    "none",
    "-semihosting-config",
    "enable=on,target=native",
    "-icount",
    "shift=0",
]
MODULES = ["m7_laws", "m7_robot", "m7_control", "m7_supervisor", "m7_protocol", "m7_common"]
M7_HZ = 480e6  # an STM32H7's core clock: what the instruction counts mean there at CPI ~1


def double(bits):
    return struct.unpack(">d", bytes.fromhex(bits[2:]))[0]


def sizes(build):
    out = {}
    for m in MODULES:
        text = subprocess.run(
            ["arm-none-eabi-size", "-t", str(build / f"lib{m}.a")], capture_output=True, text=True, check=True
        ).stdout.splitlines()
        t, d, b = (int(x) for x in text[-1].split()[:3])  # the (TOTALS) line
        out[m] = {"flash_bytes": t + d, "static_ram_bytes": d + b}
    elf = (
        subprocess.run(["arm-none-eabi-size", str(build / "m7_replay.elf")], capture_output=True, text=True, check=True)
        .stdout.splitlines()[-1]
        .split()
    )
    out["m7_replay.elf (with the golden vectors)"] = {
        "flash_bytes": int(elf[0]) + int(elf[1]),
        "static_ram_bytes": int(elf[1]) + int(elf[2]),
    }
    return out


def main():
    build, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    run = subprocess.run(QEMU + ["-kernel", str(build / "m7_replay.elf")], capture_output=True, text=True, timeout=600)
    lines = [json.loads(line) for line in (run.stdout + run.stderr).splitlines() if line.startswith("{")]
    sets = {}
    for d in lines:
        if "set" not in d:
            continue
        ipt = d["instructions_per_tick_x1000"] / 1000.0
        sets[d["set"]] = {
            "calls": d["calls"],
            "instructions_mean": round(d["ticks"] * ipt / max(d["calls"], 1)),
            "instructions_max": round(d["ticks_max"] * ipt),
            "values": d["values"],
            "bit_identical": d["bit_identical"],
            "max_rel_err": double(d["max_rel_err_bits"]),
            "max_rel_err_first_tenth": double(d["max_rel_err_first_tenth_bits"]),
            "tolerance": double(d["tolerance_bits"]),
            "stack_bytes": d["stack_bytes"],
            "pass": d["pass"],
        }
    passed = run.returncode == 0 and bool(lines) and lines[-1] == {"pass": True}
    door = sets.get("door_step", {})
    res = {
        "benchmark": "m7",
        "board": "qemu-system-arm -M mps2-an500 (Cortex-M7, fpv5-d16), -icount shift=0",
        "compiler": subprocess.run(
            ["arm-none-eabi-gcc", "--version"], capture_output=True, text=True
        ).stdout.splitlines()[0],
        "flags": "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -ffp-contract=off, no heap",
        "pass": passed,
        "sets": sets,
        "modules": sizes(build),
        "state_bytes": next((d["state_bytes"] for d in lines if "state_bytes" in d), {}),
        "door_step_instructions_target": 48000,
        # AES-CMAC of one authenticated frame (protocol/cmac.h): the 64-byte set is 4 blocks, a frame's ID, payload
        # and freshness (74 bytes) 5; a step verifies the state's MAC and signs its command: two of them
        "cmac_frame_74B_instructions": round(sets.get("cmac_64_bytes", {}).get("instructions_mean", 0) * 5 / 4),
        "door_step_with_two_macs_instructions": round(
            door.get("instructions_mean", 0) + 2 * sets.get("cmac_64_bytes", {}).get("instructions_mean", 0) * 5 / 4
        ),
        # measured (protocol/frame_auth.h): the JointState held and its tag checked, the TorqueCommand's tag made;
        # the worst door step and the worst authentication together against the budget
        "auth_step_instructions": sets.get("auth_state_and_command", {}).get("instructions_mean", 0),
        "door_step_with_auth_worst_instructions": door.get("instructions_max", 0)
        + sets.get("auth_state_and_command", {}).get("instructions_max", 0),
        "door_step_us_at_480MHz_cpi1": round(door.get("instructions_mean", 0) / M7_HZ * 1e6, 1),
        "door_step_worst_us_at_480MHz_cpi1": round(door.get("instructions_max", 0) / M7_HZ * 1e6, 1),
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    strict_json.write(out, res)  # strict JSON: a set without a bound (tolerance inf) is written as null
    for name, s in sets.items():
        print(
            f"m7: {name:22s} {s['instructions_mean']:9d} instructions/call (max {s['instructions_max']}), "
            f"{s['bit_identical']}/{s['values']} bit-identical, max rel. error {s['max_rel_err']:.1e} "
            f"(bound {s['tolerance']:.0e}), stack {s['stack_bytes']} B{'' if s['pass'] else '  FAIL'}"
        )
    print(f"m7: {'pass' if passed else 'FAIL'}; results in {out}")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
