"""Paper 2's experiments, planned: each experiment's base scene, laws and levels, the simulated subjects, and the
runs as typed jobs (Job): the recorded trials, the practice trials before them, and, for the level experiments, the
unpractised operator's companion runs. Every run's scene file is written under OUT/runs (practice:
OUT/runs/practice)."""

import json
import pathlib
import subprocess
import tomllib
from dataclasses import asdict, dataclass, field

import numpy as np

from varimp_tools import config_keys, locations

EXPERIMENTS = {
    # name: (scene, laws, repetitive, levels)
    "field_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, None),
    "field_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, None),
    "levels_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, (1, 2, 3, 4, 5)),
    "levels_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, (1, 2, 3, 4, 5)),
    "carving": ("carving.toml", ("off", "velocity", "adaptive"), False, None),
    "grinding": ("grinding.toml", ("off", "velocity", "ilc"), True, None),
}
LAW_NAMES = {
    "off": "control off",
    "velocity": "velocity-based",
    "adaptive": "impedance learning (adaptive)",
    "ilc": "impedance learning (iterative)",
}
# Each experiment's controller configs, configs/paper2/<set>_<law>.toml: the parameters paper 2 states for it
# (Section V-C keeps V-A's and V-B's: "The parameters ... were maintained as in Sections V.A-B").
CONFIG_SET = {
    "field_nonrep": "field_nonrep",
    "field_rep": "field_rep",
    "levels_nonrep": "field_nonrep",
    "levels_rep": "field_rep",
    "carving": "carving",
    "grinding": "grinding",
}
# paper 2's design: 6 subjects x 5 trials; the level sweeps with 1 subject (5 trials at each level)
ALL_SUBJECTS = {"levels_nonrep": 1, "levels_rep": 1}
# Practice before the recorded trials (paper 2: subjects "practiced the task. Recording began when the subject felt
# confident"; Section VI: "allowed to practice until becoming familiar"): each subject practises each condition (and
# level) for PRACTICE_TRIALS trials, each teaching the operator's feedforward the next starts from (feedback-error
# learning in the state-space form of trial-by-trial adaptation, sim_plant/scene/human_practice.hpp: four trials reach
# its asymptote, 75 % of a force felt through the arm alone), with seeds of their own; the recorded trials start from
# the last one's. The practice runs are checked like any run; their logs are not kept.
PRACTICE_TRIALS = 4
PRACTICE_SEED = 500  # practice trial k of subject i has seed 1000 i + 500 + k (recorded trials: 1000 i + 1 ..)


class PlanError(ValueError):
    """A scene or config the experiment cannot use, named."""


@dataclass
class Job:
    """One lock-step run: what it runs, and (filled in as it runs and is checked) what came of it."""

    name: str
    law: str
    subject: int
    trial: int  # 1.. for recorded trials, -k for the k-th practice trial
    level: object  # the field level, or None
    K_h_N_m: float  # the subject's own arm stiffness (unpractised)
    passes: int
    scene: str
    config: str
    log: dict  # {"telemetry": path, "ground_truth": path}
    practice_out: str = ""  # practice: the feedforward profile this trial writes
    practised_after: list = field(default_factory=list)  # the practice trial (Job) this one starts from
    unpractised: bool = False  # the unpractised operator's companion run (reported, no sample)
    point: dict = field(default_factory=dict)  # a sweep's grid point: seed, base scene, scene keys, params
    plant: dict = None
    ctrl: dict = None
    run_error: str = ""
    valid: bool = None
    invalid_reason: str = None
    wrench_refused_steps: int = 0
    rrd: str = ""

    def record(self):
        """For plan.json (the practice it followed by name)."""
        r = asdict(self)
        r["practised_after"] = [p.name for p in self.practised_after]
        return r


def config_path(config_dir, experiment, law):
    """The controller config of an experiment's law (config_dir: a folder of <set>_<law>.toml)."""
    return pathlib.Path(config_dir) / f"{CONFIG_SET[experiment]}_{law}.toml"


def subjects(n, seed):
    """Per-subject arm impedance and pace (seeded): K_h ~ 300 N/m +-20 %, K_hv ~ 30 Ns/m +-20 %, pace +-10 %."""
    rng = np.random.default_rng(seed)
    return [
        {
            "K_h_N_m": float(300 * rng.uniform(0.8, 1.2)),
            "K_hv_Ns_m": float(30 * rng.uniform(0.8, 1.2)),
            "pace": float(rng.uniform(0.9, 1.1)),
        }
        for _ in range(n)
    ]


def resolved(program, flag, path):
    """A scene (varimp_plant) or controller config (varimp_ctrl) as the program resolves it, as data."""
    p = subprocess.run([str(locations.program(program)), flag, str(path), "--check"], capture_output=True, text=True)
    if p.returncode != 0:
        raise PlanError(p.stderr.strip())
    return tomllib.loads(p.stdout)


def subject_scene(s, subject, trial_seed, level, feedforward=None):
    """The resolved base scene with the subject's arm and pace, the trial's seed, the field level and the
    feedforward the subject's practice taught (a profile file, or None: none yet)."""
    s = json.loads(json.dumps(s))  # deep copy
    h = s["human"]
    if h["source"] != "model":
        raise PlanError('the base scene\'s human.source must be "model" (the simulated subject)')
    h["K_h_N_m"], h["K_hv_Ns_m"], h["seed"] = subject["K_h_N_m"], subject["K_hv_Ns_m"], trial_seed
    h["period_s"] = h["period_s"] * subject["pace"]
    h.pop("feedforward_file", None)
    if feedforward and h["practised"]:
        h["feedforward_file"] = str(pathlib.Path(feedforward).resolve())
    s["scene"]["duration_s"] = h["start_s"] + h["iterations"] * (h["period_s"] * 1.25 + h["pause_s"]) + 1.0
    if level is not None:
        s["field"]["level"] = level
    return s


def job_at(folder, name, scene, **fields):
    """A job whose scene is written to folder/NAME.scene.toml, its logs beside it."""
    folder = pathlib.Path(folder)
    path = folder / f"{name}.scene.toml"
    config_keys.write("scene", path, scene)
    return Job(
        name=name,
        passes=scene["human"]["iterations"],
        scene=str(path),
        log={k: str(folder / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")},
        **fields,
    )


def chain(runs, scene, sub, si, law, level, config, trials, practice_trials):
    """One subject's practice chain under one law (and level) and the recorded trials after it: (practice, recorded)."""
    head = {"law": law, "subject": si + 1, "level": level, "K_h_N_m": sub["K_h_N_m"], "config": config}
    prefix = f"{'' if level is None else f'L{level}_'}s{si + 1}"
    feedforward, after, practice = None, [], []
    for k in range(practice_trials):
        name = f"{prefix}_p{k + 1}_{law}"
        out = runs / "practice" / f"{name}.feedforward.csv"
        job = job_at(
            runs / "practice",
            name,
            subject_scene(scene, sub, 1000 * si + PRACTICE_SEED + k + 1, level, feedforward),
            trial=-(k + 1),
            practice_out=str(out),
            practised_after=list(after),
            **head,
        )
        practice.append(job)
        feedforward, after = out, [job]
    recorded = [
        job_at(
            runs,
            f"{prefix}_t{t + 1}_{law}",
            subject_scene(scene, sub, 1000 * si + t + 1, level, feedforward),
            trial=t + 1,
            practised_after=list(after),
            **head,
        )
        for t in range(trials)
    ]
    return practice, recorded


def plan(
    experiment, out, n_subjects, trials, seed, scene_path=None, configs_path=None, practice_trials=PRACTICE_TRIALS
):
    """The experiment's runs (Jobs), its practice runs in rounds (round k: every subject's and condition's k-th practice
    trial) and its plan (for plan.json)."""
    base, laws, repetitive, levels = EXPERIMENTS[experiment]
    base = pathlib.Path(scene_path) if scene_path else locations.data("scenes") / base
    config_dir = pathlib.Path(configs_path) if configs_path else locations.data("configs") / "paper2"
    runs = pathlib.Path(out) / "runs"
    (runs / "practice").mkdir(parents=True, exist_ok=True)
    subs = subjects(n_subjects, seed)
    scene = resolved("varimp_plant", "--scene", base)
    practice_trials = practice_trials if scene["human"]["practised"] else 0  # an unpractised operator learns nothing
    configs = {law: resolved("varimp_ctrl", "--config", config_path(config_dir, experiment, law)) for law in laws}
    jobs, rounds = [], [[] for _ in range(practice_trials)]
    for level in levels or (None,):
        for si, sub in enumerate(subs):
            for law in laws:
                practice, recorded = chain(
                    runs,
                    scene,
                    sub,
                    si,
                    law,
                    level,
                    str(config_path(config_dir, experiment, law)),
                    trials,
                    practice_trials,
                )
                for k, job in enumerate(practice):
                    rounds[k].append(job)
                jobs += recorded
    if levels and scene["human"]["practised"]:
        # what the unpractised operator of eq. 2 does at the top level: one trial per law, reported, no sample
        s = json.loads(json.dumps(scene))
        s["human"]["practised"] = False
        s = subject_scene(s, subs[0], 1, max(levels))
        jobs += [
            job_at(
                runs,
                f"L{max(levels)}_s1_t1_{law}_unpractised",
                s,
                law=law,
                subject=1,
                trial=1,
                level=max(levels),
                K_h_N_m=subs[0]["K_h_N_m"],
                config=str(config_path(config_dir, experiment, law)),
                unpractised=True,
            )
            for law in laws
        ]
    return (
        jobs,
        rounds,
        {
            "experiment": experiment,
            "repetitive": repetitive,
            "laws": list(laws),
            "levels": list(levels or []),
            "subjects": subs,
            "trials": trials,
            "practice_trials": practice_trials,
            "base_scene": str(base),
            "scene": scene,
            "configs": configs,
        },
    )
