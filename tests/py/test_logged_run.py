"""A program that cannot be started fails its run (RunFailed, naming the program and why), so an experiment
marks that run invalid and goes on instead of ending with a traceback. Nothing is sent: no plant starts."""
import pytest

from varimp_tools import logged_run


def test_a_program_that_cannot_start_fails_the_run(tmp_path, monkeypatch):
    monkeypatch.setenv("VARIMP_BIN_DIR", str(tmp_path))  # no programs there
    logs = {"telemetry": tmp_path / "t.lcmlog", "ground_truth": tmp_path / "g.lcmlog"}
    with pytest.raises(logged_run.RunFailed, match=f"cannot start {tmp_path}/varimp_plant: No such file or directory"):
        logged_run.run_logged("udpmc:239.74.163.2:43199:0", "scene.toml", "ctrl.toml", logs)
