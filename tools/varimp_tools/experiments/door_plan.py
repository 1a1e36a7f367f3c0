"""Paper 1's door experiment, planned (Section III): the nominal door the controller is told, the model trained for it
(varimp_tools.teach), Case 2's scale and Case 3's constant CDS by paper 1's rules, and the four runs (DoorRun) with
their controller configs and scenes written under the output folder."""

import json
import math
import pathlib
import subprocess
import sys
import tomllib
from dataclasses import asdict, dataclass, field

import numpy as np

from varimp_tools import config_keys, demonstrations, locations, strict_json

RUNS = {"case1": 1, "case2": 2, "case3": 3, "intervention": 1}
CASES = ("case1", "case2", "case3")
# Paper 1: "The door opening task lasted 10 s, starting and ending at 17 s and 27 s respectively." Here the opening
# begins OPEN_START_S after the start (the approach's settle and the grasp: door.settle_s + door.grasp_s and a step).
OPEN_S, OPEN_START_S = 10.0, 0.75
# The intervention is a force at the handle [N] resisting the opening over a window: someone holding the door. A
# force, not a hinge torque, so that it means the same to the arm on any door (the torque is F times the real
# door's radius); 50 N is more than the arm's compliance along the arc yields before its planner waits (stiffness
# ~800 N/m times the 5 cm rule: ~40 N), so the robot is held and waits, as in paper 1's Fig. 5c. Paper 1 gives the
# intervention's times ("at around 11 s and 27 s") but not that run's opening, so the window keeps its place in the
# opening: from 55 % of the planned opening, for 2 s.
INTERVENTION_N, INTERVENTION_AT, INTERVENTION_S = 50.0, 0.55, 2.0


class DoorError(RuntimeError):
    """A program of the plan failed, or the scene is no door: the message names it."""


def default_intervention(open_s):
    t0 = OPEN_START_S + INTERVENTION_AT * open_s
    return (INTERVENTION_N, round(t0, 3), round(t0 + INTERVENTION_S, 3))


_PERSON = demonstrations.Person()


@dataclass
class DoorOptions:
    """What the experiment is asked for (the CLI's options; stance_study sets the demonstrator's stance)."""

    out: str
    scene: str = str(locations.data("scenes") / "door.toml")
    model: str = None  # a GMR model file; None: train one for the nominal door
    hinge: str = "nominal"  # the planner's circle: nominal (paper 1) or estimate
    opening_deg: float = 60.0
    open_s: float = OPEN_S
    law: str = "eq25"
    r: float = 1e-6  # LQR control weight (paper 1)
    intervention: tuple = None  # (N, from_s, to_s); None: default_intervention(open_s)
    duration_s: float = None  # simulated time per run; None: the opening + 6 s
    runs: tuple = tuple(RUNS)
    rrd: bool = False
    auth_key: str = None  # both programs' --auth-key file (authenticated frames); None: without
    engine: str = "ode"  # the plant's --engine
    height: float = _PERSON.height_m
    front: float = _PERSON.front_m
    lateral: float = _PERSON.lateral_m
    swivel_deg: float = math.degrees(_PERSON.swivel_rad)
    handle_above_floor: float = _PERSON.handle_above_floor_m

    def __post_init__(self):
        self.intervention = tuple(self.intervention) if self.intervention else default_intervention(self.open_s)
        self.duration_s = self.duration_s or self.open_s + 6.0

    def demonstrator(self):
        return {
            "height_m": self.height,
            "front_m": self.front,
            "lateral_m": self.lateral,
            "swivel_deg": self.swivel_deg,
            "handle_above_floor_m": self.handle_above_floor,
        }


@dataclass
class DoorRun:
    """One of the four runs: what it runs, and (filled in as it runs and is checked) what came of it."""

    name: str
    case: int
    config: str
    scene: str
    log: dict  # {"telemetry": path, "ground_truth": path}
    plant: dict = field(default_factory=dict)
    ctrl: dict = field(default_factory=dict)
    run_error: str = ""
    wall_s: float = 0.0
    valid: bool = None
    invalid_reason: str = None
    rrd: str = ""

    def record(self):
        return asdict(self)


def run_from_record(name, r):
    """The DoorRun plan.json holds under name."""
    return DoorRun(**{**{k: v for k, v in r.items() if k in DoorRun.__dataclass_fields__}, "name": name})


def run_tool(args, text=None):
    p = subprocess.run([str(a) for a in args], input=text, capture_output=True, text=True)
    if p.returncode != 0:
        raise DoorError(f"{' '.join(map(str, args))}: {p.stderr.strip()}")
    return p.stdout


def resolved_scene(scene):
    """The scene as the plant reads it (every key, defaults filled in)."""
    s = tomllib.loads(run_tool([locations.program("varimp_plant"), "--scene", scene, "--check"]))
    if s["scene"]["kind"] != "door":
        raise DoorError(f'{scene}: scene.kind must be "door", is "{s["scene"]["kind"]}"')
    return s


def start_tcp(q0):
    out = run_tool([locations.program("varimp_math"), "fk", "--tcp"], " ".join(map(repr, q0)) + "\n").split()
    return np.array([float(v) for v in out[:3]])


def handle(hinge, R, theta, z):
    return np.array([hinge[0] - R * math.sin(theta), hinge[1] - R * math.cos(theta), z])


def gmr_cds(model, points):
    out = run_tool(
        [locations.program("varimp_math"), "gmr", "--model", model],
        "".join(" ".join(repr(float(v)) for v in p) + "\n" for p in points),
    )
    return [np.array([float(v) for v in line.split()]).reshape(3, 3) for line in out.splitlines()]


def lqr_K(cds_list, r):
    text = "".join(
        " ".join(repr(float(c[i, j])) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))) + "\n"
        for c in cds_list
    )
    out = run_tool([locations.program("varimp_math"), "lqr", "--r", repr(r), "--dt", "0.001"], text)
    return [np.array([float(v) for v in line.split()[:9]]).reshape(3, 3) for line in out.splitlines()]


def write_config(path, values):
    """A controller config from {"table.key": value} (numpy arrays as flat lists)."""
    tables = {}
    for key, v in values.items():
        table, name = key.split(".")
        tables.setdefault(table, {})[name] = (
            [float(x) for x in np.ravel(v)] if isinstance(v, (list, tuple, np.ndarray)) else v
        )
    config_keys.write("ctrl_config", path, tables)


def xy_ratio(c):
    """Major over minor axis of a CDS's x-y block (1: isotropic in the plane)."""
    w = np.linalg.eigvalsh(np.asarray(c)[:2, :2])
    return float(w[1] / w[0])


def major_to_panel_deg(c, theta):
    """Angle [deg, 0..90] between a CDS's x-y major axis and the nominal panel at opening angle theta."""
    w, V = np.linalg.eigh(np.asarray(c)[:2, :2])
    panel = np.array([math.sin(theta), math.cos(theta)])  # handle -> hinge
    return float(math.degrees(math.acos(min(1.0, abs(float(V[:, 1] @ panel))))))


def trained_model(o, out, hinge, R, tcp):
    """The GMR model: the option's, or one trained from the demonstrator's demonstrations on the nominal door."""
    if o.model:
        return pathlib.Path(o.model)
    run_tool(
        [
            sys.executable,
            "-m",
            "varimp_tools.teach",
            "--out",
            out / "teach",
            "--quiet",
            "--hinge",
            repr(float(hinge[0])),
            repr(float(hinge[1])),
            "--door-radius",
            repr(float(R)),
            "--handle-height",
            repr(float(tcp[2])),
            "--opening-deg",
            repr(o.opening_deg),
            "--duration",
            repr(o.open_s),
            *demonstrations.person_argv(o),
        ]
    )
    return out / "teach" / "model.gmr"


def case_runs(o, out, s, tcp, hinge, K_c, base):
    """The runs asked for, each with its config (the case's constant stiffness for the tank) and scene written."""
    runs = {}
    for name, case in RUNS.items():
        if name not in o.runs:
            continue
        cfg = out / f"{name}.ctrl.toml"
        write_config(cfg, {**base, "door.case": case, "door.K_c_N_m": 0.5 * (K_c[case] + K_c[case].T)})
        scene = json.loads(json.dumps(s))  # deep copy of the resolved scene
        if name == "intervention":
            force, t0, t1 = o.intervention
            real_radius = float(np.linalg.norm(tcp[:2] - (hinge + np.array(s["door"]["hinge_offset_m"]))))
            scene["door"]["intervention"] = {"torque_Nm": force * real_radius, "start_s": t0, "end_s": t1}
        scene_path = out / f"{name}.scene.toml"
        config_keys.write("scene", scene_path, scene)
        runs[name] = DoorRun(
            name=name,
            case=case,
            config=str(cfg),
            scene=str(scene_path),
            log={k: str(out / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")},
        )
    return runs


def prepare(o):
    """Scene, nominal door, model and the runs' configs and scenes, written under o.out; the plan (its "runs"
    DoorRuns)."""
    out = pathlib.Path(o.out)
    out.mkdir(parents=True, exist_ok=True)
    s = resolved_scene(o.scene)
    door = s["door"]
    R, target = door["radius_m"], math.radians(o.opening_deg)
    tcp = start_tcp(s["arm"]["q0_rad"])
    hinge = np.array([tcp[0], tcp[1] + R])  # nominal: the closed handle at the start TCP
    model = trained_model(o, out, hinge, R, tcp)
    thetas = np.linspace(0.0, target, 60)
    cds = gmr_cds(model, [handle(hinge, R, th, tcp[2]) for th in thetas])
    K1 = lqr_K(cds, o.r)
    scale = math.sqrt(
        np.mean([np.linalg.det(k[:2, :2]) for k in K1]) / np.mean([np.linalg.det(c[:2, :2]) for c in cds])
    )
    # paper 1: "the average stiffness along the whole path was considered as the constant stiffness in each case"
    K_c = {1: np.mean(K1, axis=0), 2: scale * np.mean(cds, axis=0), 3: lqr_K([cds[0]], o.r)[0]}
    base = {
        "controller.mode": "door",
        "door.hinge": o.hinge,
        "door.model": str(model.resolve()),
        "door.hinge_m": hinge[:2],
        "door.handle_z_m": float(tcp[2]),
        "door.radius_m": float(R),
        "door.target_rad": target,
        "door.open_s": o.open_s,
        "door.r": o.r,
        "door.scale": scale,
        "door.case3_cds": cds[0],
        "door.law": o.law,
    }
    plan = {
        "engine": o.engine,
        "hinge_planner": o.hinge,
        "law": o.law,
        "open_s": o.open_s,
        "grasp": door["grasp"],
        "grasp_stiffness_N_m": door["grasp_stiffness_N_m"],
        "grasp_damping_Ns_m": door["grasp_damping_Ns_m"],
        "nominal_hinge_m": hinge[:2].tolist(),
        "radius_m": R,
        "handle_z_m": float(tcp[2]),
        "target_rad": target,
        "hinge_offset_m": door["hinge_offset_m"],
        "case2_scale": scale,
        "case3_cds": cds[0].tolist(),
        "intervention": list(o.intervention),
        "door_friction_Nm": door["friction_Nm"],
        "cds_xy_ratio_span": [float(min(xy_ratio(c) for c in cds)), float(max(xy_ratio(c) for c in cds))],
        "cds_xy_ratio": [xy_ratio(c) for c in cds],
        "cds_major_to_panel_deg": [major_to_panel_deg(c, th) for c, th in zip(cds, thetas)],
        "demonstrator": None if o.model else o.demonstrator(),
        "K_c_N_m": {str(c): K.tolist() for c, K in K_c.items()},
        "runs": case_runs(o, out, s, tcp, hinge, K_c, base),
    }
    # the thresholds the controller applied, as it resolved its config (every case shares them)
    cfg = tomllib.loads(
        run_tool([locations.program("varimp_ctrl"), "--config", plan["runs"]["case1"].config, "--check"])
    )["door"]
    plan.update({k: cfg[k] for k in ("tank_T_low_J", "tank_T0_J", "max_error_m", "still_speed_m_s")})
    write_plan(out, plan)
    return plan


def write_plan(out, plan):
    """plan.json, its runs as records."""
    strict_json.write(
        pathlib.Path(out) / "plan.json", {**plan, "runs": {n: r.record() for n, r in plan["runs"].items()}}
    )
