"""Paper 2's runs, run and checked: each Job a lock-step closed loop over a bus of its own (logged_run), its logs read
back (run_log) and the run's validity decided (run_validity) before anything is measured."""

import pathlib
import tomllib

import numpy as np

from varimp_tools import run_validity, strict_json, view
from varimp_tools.logged_run import RunFailed, map_on_buses, run_logged
from varimp_tools.progress import Progress
from varimp_tools.run_log import LogError, read_run, select_rows


def run_one(job, can_uri, rrd=False, auth_key=None, engine=None):
    """One logged run over can_uri; a program that fails makes the run invalid, it does not stop the experiment.
    rrd: also a rerun recording beside the logs (varimp-view). A practice run (job.practice_out) writes the
    feedforward it taught the operator there. engine: the plant's --engine (None: ode)."""
    bad = next((f for f in job.practised_after if not f.valid), None)
    if bad:  # a subject whose practice went wrong is not a practised subject: the first bad trial says why
        job.run_error = (
            bad.run_error
            if bad.run_error.startswith("practice trial ")
            else f"practice trial {bad.name} is invalid: {bad.invalid_reason}"
        )
        return
    try:
        args = ("--practice-out", job.practice_out) if job.practice_out else ()
        job.plant, job.ctrl = run_logged(
            can_uri, job.scene, job.config, job.log, args, auth_key=auth_key, engine=engine
        )
    except RunFailed as e:
        job.run_error = str(e)
        return
    if rrd:
        job.rrd = str(pathlib.Path(job.log["telemetry"]).with_name(f"{job.name}.rrd"))
        view.record(list(job.log.values()), job.rrd)


def load(job):
    """The run's per-step arrays on the ground-truth steps the controller answered (varimp_tools.run_log)."""
    tm, gt, at = read_run(job.log)  # LogError: the caller makes the run invalid
    ok = at >= 0
    g, t = select_rows(gt, at[ok]), select_rows(tm, ok)  # the answered steps of ground truth and telemetry
    return (
        tm,
        gt,
        at,
        {
            "t": g["sim_time_s"],
            "passes": g["human_pass"],
            "moving": g["human_target_moving"] != 0,
            "x": g["O_p_TCP_m"] - g["O_p_task_origin_m"],
            "x_h": g["O_p_human_target_m"] - g["O_p_task_origin_m"],
            "x_r": t["O_p_EE_d_m"] - g["O_p_task_origin_m"],  # guided mode: eq. 5's reference in O
            "f_h": g["O_W_human"][:, :3],
            "v": g["O_v_TCP"][:, :3],
            "d": np.where(
                np.any(g["O_W_disturbance"][:, :3] != 0, axis=1, keepdims=True),
                g["O_W_disturbance"][:, :3],
                g["O_W_contact"][:, :3],
            ),
            "u": t["O_u_N"],
            "d_hat": t["O_d_hat_N"],
            "iteration": t["iteration"],
        },
    )


def validity(job, tm, gt, at):
    """The run's validity (varimp_tools.run_validity), the task being the human's passes, all of them done."""
    if job.run_error:
        return {"valid": False, "invalid_reason": job.run_error, "wrench_refused_steps": 0}
    n = int(job.passes)
    done = int(gt["human_pass"][-1]) >= n
    return run_validity.check(
        tm,
        gt,
        at,
        job.ctrl or {},
        job.plant or {},
        (done, f"the human's target ended in pass {int(gt['human_pass'][-1]) + 1} of {n}"),
    )


def check(job):
    """The run's validity from its logs, into the job."""
    try:
        tm, gt, at, _ = load(job) if not job.run_error else (None, None, None, None)
        v = validity(job, tm, gt, at)
    except LogError as e:
        v = {"valid": False, "invalid_reason": f"logs unreadable: {e}", "wrench_refused_steps": 0}
    job.valid, job.invalid_reason, job.wrench_refused_steps = v["valid"], v["invalid_reason"], v["wrench_refused_steps"]


def execute(jobs, rounds, workers, rrd, label, bus="shm", auth_key=None, engine=None):
    """The practice rounds one after the other, then the recorded runs, each set on one pool of `workers` runs at a
    time, each run on its own bus (logged_run.map_on_buses), checked as it ends (the longest first, so that no long
    run starts last and runs alone). A practice run's logs go once it is checked."""
    bar = Progress(len(jobs) + sum(map(len, rounds)), "run", label)

    def work(job, can_uri):
        run_one(job, can_uri, rrd and not job.practice_out, auth_key, engine)
        check(job)
        if job.practice_out:
            for f in job.log.values():
                pathlib.Path(f).unlink(missing_ok=True)
        bar.step()

    with bar:
        for runs in [*rounds, jobs]:
            longest_first = sorted(
                runs, key=lambda j: -tomllib.loads(pathlib.Path(j.scene).read_text())["scene"]["duration_s"]
            )
            map_on_buses(work, longest_first, workers, bus)


def finish(out, meta, jobs, rounds, wall_s):
    """plan.json: the plan, every recorded and practice run with what came of it."""
    strict_json.write(
        pathlib.Path(out) / "plan.json",
        {
            **meta,
            "jobs": [j.record() for j in jobs],
            "practice": [j.record() for r in rounds for j in r],
            "wall_s": wall_s,
        },
    )


def invalid_exit(rows, allow):
    """The runner's exit code over the recorded runs (the unpractised operator's are expected to fail: reported)."""
    return run_validity.exit_code(
        "guided_experiment", [(r["name"], r) for r in rows if not r.get("unpractised")], allow
    )
