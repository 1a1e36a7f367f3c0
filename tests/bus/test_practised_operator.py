"""Paper 2's simulated subject at the hardest level, L = 5, with control off: after the runner's practice (four
trials, each teaching the operator's feedforward, sim_plant/scene/human_practice.hpp) the human's force stays
within 1.5 x (the disturbance on the path + the inertial terms) and below the controller's 60 N bound, in
both level experiments' fields; the unpractised operator of eq. 2 (human.practised = false) yields to the
field and pushes past the bound (the runs the experiments lost at L5 before). Lock-step on shm buses."""

import numpy as np
import pytest
import tomli_w
from scene_reference import paper2_field

from varimp_tools import locations
from varimp_tools.experiments import guided_plan as gp
from varimp_tools.logged_run import bus_uri, run_logged
from varimp_tools.run_log import read_run, select_rows


def subject_run(tmp_path, experiment, practised):
    """Subject 1 of the experiments' seed at L5 under control off: the runner's practice chain (when practised),
    then one recorded trial. Returns that trial's answered ground-truth rows."""
    base, _, _, _ = gp.EXPERIMENTS[experiment]
    scene = gp.resolved("varimp_plant", "--scene", locations.data("scenes") / base)
    scene["human"]["practised"] = practised
    sub = gp.subjects(1, 1)[0]
    config = gp.config_path(locations.data("configs") / "paper2", experiment, "off")
    feedforward = None
    for k in range(gp.PRACTICE_TRIALS if practised else 0):
        path = tmp_path / f"p{k + 1}.scene.toml"
        path.write_text(tomli_w.dumps(gp.subject_scene(scene, sub, gp.PRACTICE_SEED + k + 1, 5, feedforward)))
        feedforward = tmp_path / f"p{k + 1}.feedforward.csv"
        logs = {n: str(tmp_path / f"p{k + 1}.{n}.lcmlog") for n in ("telemetry", "ground_truth")}
        run_logged(bus_uri("shm", 300 + k), path, config, logs, ("--practice-out", str(feedforward)))
    path = tmp_path / "t1.scene.toml"
    path.write_text(tomli_w.dumps(gp.subject_scene(scene, sub, 1, 5, feedforward)))
    logs = {n: str(tmp_path / f"t1.{n}.lcmlog") for n in ("telemetry", "ground_truth")}
    run_logged(bus_uri("shm", 310), path, config, logs)
    tm, gt, at = read_run(logs)
    return select_rows(gt, at[at >= 0]), scene


@pytest.mark.netns_only
@pytest.mark.parametrize("experiment,kind", [("levels_nonrep", "linear"), ("levels_rep", "periodic")])
def test_the_practised_subject_holds_level_5_within_the_bound(tmp_path, experiment, kind):
    g, scene = subject_run(tmp_path, experiment, True)
    origin = g["O_p_task_origin_m"]
    x_h, v_h = g["O_p_human_target_m"] - origin, g["O_v_human_target_m_s"]
    f_h = np.linalg.norm(g["O_W_human"][:, :2], axis=1)
    # the hand bound: the field at the human's target, and what the human's own model of the robot pushes
    # (M_h x_h'' + B_h x_h', x_h'' by differences of the logged x_h', inside a pass's movement: at its ends the
    # target's speed steps from and to rest)
    d_path = np.linalg.norm([paper2_field(kind, 5, x, v)[:2] for x, v in zip(x_h, v_h)], axis=1)
    moving = g["human_target_moving"] != 0
    inside = moving & np.roll(moving, 2) & np.roll(moving, -2)
    a_h = np.where(inside[:, None], np.gradient(v_h, 1e-3, axis=0), 0.0)
    h = scene["human"]
    inertial = np.linalg.norm((h["M_h_kg"] * a_h + h["B_h_Ns_m"] * v_h)[:, :2], axis=1)
    bound = 1.5 * np.max(d_path + inertial)
    print(
        f"{experiment} L5, control off, practised: peak |f_h| {f_h.max():.1f} N, 1.5 x (|d| on the path + inertial) "
        f"{bound:.1f} N, peak |d| on the path {d_path.max():.1f} N"
    )
    assert f_h.max() <= bound and f_h.max() < 60.0
    assert f_h.max() > 0.5 * d_path.max()  # it does push against the field


@pytest.mark.netns_only
def test_the_unpractised_subject_pushes_past_the_bound_at_level_5(tmp_path):
    g, _ = subject_run(tmp_path, "levels_nonrep", False)
    f_h = np.linalg.norm(g["O_W_human"][:, :2], axis=1)
    print(f"levels_nonrep L5, control off, unpractised (eq. 2, K_h ~ 300 N/m): peak |f_h| {f_h.max():.1f} N")
    assert f_h.max() > 60.0
