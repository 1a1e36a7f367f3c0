"""The whole varimp_ctrl for arm64 Linux (make cross-aarch64): it builds from the host's module lists
(firmware/sources.cmake) and, under qemu-aarch64 against the native plant, gives paper 1's door Case 1 metrics
within the README's bound of the native controller's (1e-9 relative) and the very same TCP path."""

import json
import subprocess

from conftest import ROOT

COMPARE = ROOT / "build" / "aarch64" / "compare" / "compare.json"


def test_the_arm64_controller_opens_the_door_as_the_native_one():
    COMPARE.unlink(missing_ok=True)
    r = subprocess.run(["make", "-s", "cross-aarch64"], cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    c = json.loads(COMPARE.read_text())
    assert set(c["runs"]) == {"native", "aarch64"}
    for name, run in c["runs"].items():
        assert run["valid"], (name, run["invalid_reason"])
    a, b = c["runs"]["native"]["metrics"], c["runs"]["aarch64"]["metrics"]
    assert len(a) == 7 and a.keys() == b.keys()
    for k in a:
        assert abs(b[k] - a[k]) <= 1e-9 * max(abs(a[k]), 1e-12), (k, a[k], b[k])
    assert c["torque"]["steps"] == 12000
    assert c["torque"]["max_abs_diff_Nm"] < 1e-4  # below the TorqueCommand's resolution on CAN: no frame changed
    assert c["tcp_path_max_diff_m"] == 0.0  # so the plant's path is the same, bit for bit (README)


def test_every_controller_source_is_in_a_module_list():
    """A source the host build has but the cross builds do not is how arm64 once stopped linking: every
    firmware source but the two host-only tools is in firmware/sources.cmake, and the builds take their lists
    from it (none names a firmware source itself)."""
    lists = (ROOT / "firmware" / "sources.cmake").read_text()
    fw = ROOT / "firmware"
    tools = {"app/varimp_math.cpp", "app/varimp_canprobe.c"}
    sources = {str(p.relative_to(fw)) for p in fw.rglob("*") if p.suffix in (".c", ".cpp") and "targets" not in p.parts}
    assert len(sources) > 30
    missing = sorted(s for s in sources - tools if f"/{s}" not in lists)
    assert not missing, f"not in firmware/sources.cmake: {missing}"
    for build in ("CMakeLists.txt", "firmware/targets/aarch64/CMakeLists.txt", "firmware/targets/m7/CMakeLists.txt"):
        text = (ROOT / build).read_text()
        assert "sources.cmake" in text, build
        named = sorted(s for s in sources - tools if s in text)
        assert not named, f"{build} names {named} itself: add it to a list in firmware/sources.cmake"
