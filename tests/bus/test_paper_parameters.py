"""Why two of paper 2's stated values are not used as they stand (the table in firmware/laws/guided_laws.h), each
measured in the closed loop on the simulated Panda (lock-step, shm buses):
- Section V's adaptive gains are the H-MAN's (K_e = 0.1, A_f = 0.5, A_d = 1, A_c = 0.05): on the Panda they learn
  nothing measurable of the field in a trial, while Section VI-A's Panda gains do;
- Section VI-B's A_p = 350 makes the ILC's k^_p term a damper of A_p lambda <= A_p / eta = 350,000 Ns/m on e' within
  an iteration, far above the ~2 m / dt = 8,000-22,000 Ns/m an explicit 1 kHz step on the arm's 4-11 kg takes:
  the run diverges within the first pass; the 3.5 used (1/100) runs valid."""

import tomllib

import numpy as np
import pytest
import tomli_w

from varimp_tools import locations
from varimp_tools.experiments import guided_plan as gp
from varimp_tools.experiments.guided_run import validity
from varimp_tools.logged_run import bus_uri, run_logged
from varimp_tools.run_log import read_run, select_rows

CONFIGS = locations.data("configs") / "paper2"


def one_run(tmp_path, experiment, law, name, extra, slot):
    """Subject 1, trial 1 of an experiment (no practice: the laws are the point) with the experiment's config for
    law and the keys extra added to its [guided] table. Returns (validity, telemetry, ground truth) on answered
    steps."""
    base, _, _, _ = gp.EXPERIMENTS[experiment]
    scene = gp.resolved("varimp_plant", "--scene", locations.data("scenes") / base)
    path = tmp_path / f"{name}.scene.toml"
    path.write_text(tomli_w.dumps(gp.subject_scene(scene, gp.subjects(1, 1)[0], 1, None)))
    config = tmp_path / f"{name}.ctrl.toml"
    cfg = tomllib.loads(gp.config_path(CONFIGS, experiment, law).read_text())
    cfg["guided"].update(extra)
    config.write_text(tomli_w.dumps(cfg))
    logs = {n: str(tmp_path / f"{name}.{n}.lcmlog") for n in ("telemetry", "ground_truth")}
    job = gp.Job(
        name=name,
        law=law,
        subject=1,
        trial=1,
        level=None,
        K_h_N_m=0.0,
        passes=scene["human"]["iterations"],
        scene=str(path),
        config=str(config),
        log=logs,
    )
    job.plant, job.ctrl = run_logged(bus_uri("shm", slot), path, config, logs)
    tm, gt, at = read_run(logs)
    ok = at >= 0
    return validity(job, tm, gt, at), select_rows(tm, ok), select_rows(gt, at[ok])


def learned_error(tm, gt):
    """|d^ - d| / |d| in the plane over the second half of the run's answered steps."""
    half = slice(len(gt["step"]) // 2, None)
    d, d_hat = gt["O_W_disturbance"][half, :2], tm["O_d_hat_N"][half, :2]
    return float(np.sqrt(np.sum((d_hat - d) ** 2) / np.sum(d**2)))


@pytest.mark.netns_only
def test_the_h_man_gains_learn_nothing_on_the_panda(tmp_path):
    hman = {"adaptive_K_e_Ns_m": 0.1, "adaptive_A_f": 0.5, "adaptive_A_d": 1.0, "adaptive_A_c": 0.05}
    v1, tm1, gt1 = one_run(tmp_path, "field_nonrep", "adaptive", "hman", hman, 320)
    v2, tm2, gt2 = one_run(tmp_path, "field_nonrep", "adaptive", "panda", {}, 321)
    e_hman, e_panda = learned_error(tm1, gt1), learned_error(tm2, gt2)
    print(
        f"field_nonrep, |d^ - d| / |d| over the second half: H-MAN gains {100 * e_hman:.0f} %, VI-A's "
        f"{100 * e_panda:.0f} %"
    )
    assert v1["valid"] and v2["valid"], (v1, v2)
    assert e_hman > 0.9 and e_panda < 0.3


@pytest.mark.netns_only
def test_vi_bs_a_p_diverges_within_the_first_pass_and_the_value_used_does_not(tmp_path):
    v350, _, gt = one_run(tmp_path, "grinding", "ilc", "ap350", {"ilc_A_p": 350.0}, 322)
    v35, _, gt35 = one_run(tmp_path, "grinding", "ilc", "ap35", {}, 323)
    first_pass_end = gt35["sim_time_s"][np.flatnonzero(gt35["human_pass"] == 0)[-1]]
    print(
        f"grinding ILC: A_p 350: {v350['invalid_reason']}; A_p 3.5: valid {v35['valid']} (first pass ends at "
        f"{first_pass_end:.1f} s)"
    )
    assert not v350["valid"] and v35["valid"]
    step = int(v350["invalid_reason"].split("plant step ")[1].split()[0])
    assert step * 1e-3 < first_pass_end
