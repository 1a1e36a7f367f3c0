"""A program that cannot be started fails its run (RunFailed, naming the program and why), so an experiment
marks that run invalid and goes on instead of ending with a traceback. Nothing is sent: no plant starts."""

import pytest

from varimp_tools import logged_run


def test_a_program_that_cannot_start_fails_the_run(tmp_path, monkeypatch):
    monkeypatch.setenv("VARIMP_BIN_DIR", str(tmp_path))  # no programs there
    logs = {"telemetry": tmp_path / "t.lcmlog", "ground_truth": tmp_path / "g.lcmlog"}
    with pytest.raises(logged_run.RunFailed, match=f"cannot start {tmp_path}/varimp_plant: No such file or directory"):
        logged_run.run_logged("udpmc:239.74.163.2:43199:0", "scene.toml", "ctrl.toml", logs)


def test_each_slot_gets_a_bus_of_its_own_and_an_shm_bus_is_removed_after_the_run(tmp_path, monkeypatch):
    uris = {logged_run.bus_uri(kind, slot) for kind in logged_run.BUSES for slot in range(4)}
    assert len(uris) == 8 and all(u.startswith(("shm:", "udpmc:239.74.163.2:")) for u in uris)
    assert logged_run.bus_uri("udpmc", 2, ttl=0) == "udpmc:239.74.163.2:43115:0"
    with pytest.raises(ValueError, match="bus must be one of shm, udpmc"):
        logged_run.bus_uri("tcp", 0)
    monkeypatch.setattr(logged_run, "SHM_DIR", tmp_path)
    uri = logged_run.bus_uri("shm", 0)
    segment = tmp_path / f"varimp-can-{uri[4:]}"
    segment.write_bytes(b"ring")  # what the programs left: removed even when the run fails
    monkeypatch.setenv("VARIMP_BIN_DIR", str(tmp_path))  # no programs there
    logs = {"telemetry": tmp_path / "t.lcmlog", "ground_truth": tmp_path / "g.lcmlog"}
    with pytest.raises(logged_run.RunFailed):
        logged_run.run_logged(uri, "scene.toml", "ctrl.toml", logs)
    assert not segment.exists()


def test_a_pool_gives_each_concurrent_call_a_bus_of_its_own():
    """map_on_buses: 3 workers, 12 calls that overlap (each holds its bus 20 ms); no two calls at a time on
    the same bus, only the pool's own buses used (slots 100..102), the results in the items' order."""
    import threading
    import time

    in_use, seen, lock, overlap = set(), set(), threading.Lock(), []

    def call(item, can_uri):
        with lock:
            assert can_uri not in in_use, f"{can_uri} used by two calls at once"
            in_use.add(can_uri)
            seen.add(can_uri)
            overlap.append(len(in_use))
        time.sleep(0.02)
        with lock:
            in_use.remove(can_uri)
        return item * 10

    assert logged_run.map_on_buses(call, range(12), 3, "udpmc", first_slot=100) == [i * 10 for i in range(12)]
    assert seen == {logged_run.bus_uri("udpmc", 100 + w) for w in range(3)}
    assert max(overlap) == 3  # the calls did overlap: the test saw three at once


def test_the_engine_goes_to_the_plant_alone(monkeypatch):
    """engine= is the plant's --engine (the runners' --engine, make ... ENGINE=); the controller's command is the same
    on either engine."""
    seen = {}

    def capture(can_uri, scene, config, logs, plant_args, timeout_s, ctrl_cmd, ctrl_args):
        seen.update(plant=plant_args, ctrl=ctrl_args)
        return {}, {}

    monkeypatch.setattr(logged_run, "_run_logged", capture)
    logged_run.run_logged("shm:engine-arg", "s.toml", "c.toml", {}, ("--duration-s", "3"), engine="mujoco")
    assert seen == {"plant": ("--duration-s", "3", "--engine", "mujoco"), "ctrl": ()}
    logged_run.run_logged("shm:engine-arg", "s.toml", "c.toml", {}, ("--duration-s", "3"))
    assert seen["plant"] == ("--duration-s", "3")
