"""Demonstrations: CSV files of shoulder, elbow and hand positions, imported or synthesised.

CSV format (one file per demonstration, comma-separated, a header line naming the columns; any order;
extra columns are ignored):
    time_s, shoulder_x_m, shoulder_y_m, shoulder_z_m, elbow_x_m, elbow_y_m, elbow_z_m,
    hand_x_m, hand_y_m, hand_z_m
Positions are in the robot base frame O [m], time in seconds, strictly increasing. Each row must be a human
arm: both segments (shoulder-elbow, elbow-hand) SEGMENT_RANGE_M long, every point within REACH_M of O.

The synthesiser is a standing adult who pulls the door open with one hand, as paper 1's Fig. 1 shows: a
two-segment arm (upper arm, forearm to the grip) whose lengths and shoulder height follow the body height
(anthropometric fractions of stature: Winter, Biomechanics and Motor Control of Human Movement, 4th ed.,
2009, Fig. 4.1, after Drillis and Contini 1966: acromion 0.818 H, upper arm 0.186 H, forearm 0.146 H, hand
0.108 H with the grip 0.4 of the way along it). The person stands in front of the closed door on the side it
opens to (front_m from its plane) and beside the handle, away from the hinge (lateral_m along the panel), so
the door swings past them; the floor is handle_above_floor_m below the handle (DIN 18101: 1.05 m). The hand
moves along the handle's arc: handle at hinge + R (-sin phi, -cos phi, 0) at the handle height, phi from 0
to the opening angle on a minimum-jerk profile. The elbow sits on the circle of positions the two segment
lengths allow, turned about the shoulder-hand axis by the swivel angle from the lowest point of that circle
(an elbow hanging slightly out, the natural posture of a pulling arm). Only the data is expressed in the
robot base frame O: the person is where a person would stand to open this door. Trials differ by the
shoulder's place, the swivel angle and the duration (seeded).
"""

import csv
import dataclasses
import io
import math
import pathlib

import numpy as np

from . import atomic, textfile

COLUMNS = ["time_s"] + [f"{part}_{ax}_m" for part in ("shoulder", "elbow", "hand") for ax in "xyz"]


SEGMENT_RANGE_M = (0.1, 0.6)  # upper arm and forearm of any adult, generously: a row outside is not an arm
REACH_M = 3.0  # the demonstrator stands at the robot (Panda reach 0.855 m)


class DemoError(ValueError):
    """Bad demonstration input; the message names the file, line and column."""


@dataclasses.dataclass
class Demo:
    name: str
    time_s: np.ndarray  # (N,)
    shoulder: np.ndarray  # (N, 3)
    elbow: np.ndarray
    hand: np.ndarray


def arm_row_check(path, line_no, values):
    """A row whose points are out of reach or whose segments no arm has is refused, naming line and quantity."""
    points = {part: np.array(values[1 + 3 * i : 4 + 3 * i]) for i, part in enumerate(("shoulder", "elbow", "hand"))}
    for part, p in points.items():
        if np.linalg.norm(p) > REACH_M:
            raise DemoError(
                f"{path}:{line_no}: the {part} is {np.linalg.norm(p):.3f} m from the robot base, beyond {REACH_M} m"
            )
    lo, hi = SEGMENT_RANGE_M
    for name, a, b in (("upper arm (shoulder-elbow)", "shoulder", "elbow"), ("forearm (elbow-hand)", "elbow", "hand")):
        d = float(np.linalg.norm(points[b] - points[a]))
        if not lo <= d <= hi:
            raise DemoError(f"{path}:{line_no}: the {name} is {d:.3f} m long, outside [{lo}, {hi}] m")


def read_csv(path):
    path = pathlib.Path(path)
    try:
        text = textfile.read_text(path)
    except textfile.TextFileError as e:
        raise DemoError(str(e)) from None
    with io.StringIO(text, newline="") as f:
        rows = csv.reader(f)
        try:
            header = [h.strip() for h in next(rows)]
        except StopIteration:
            raise DemoError(f"{path}:1: empty file, expected a header line with {', '.join(COLUMNS)}") from None
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise DemoError(f"{path}:1: missing column '{missing[0]}' (header must name {', '.join(COLUMNS)})")
        index = [header.index(c) for c in COLUMNS]
        data = []
        for line_no, row in enumerate(rows, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            values = []
            for name, col in zip(COLUMNS, index):
                if col >= len(row):
                    raise DemoError(f"{path}:{line_no}:{col + 1}: row ends before column '{name}'")
                text = row[col].strip()
                try:
                    v = float(text)
                except ValueError:
                    raise DemoError(
                        f"{path}:{line_no}:{col + 1}: '{text}' in column '{name}' is not a number"
                    ) from None
                if not math.isfinite(v):
                    raise DemoError(f"{path}:{line_no}:{col + 1}: column '{name}' is {text}, not a finite number")
                values.append(v)
            if data and values[0] <= data[-1][0]:
                raise DemoError(f"{path}:{line_no}:{index[0] + 1}: time_s {values[0]} does not increase")
            arm_row_check(path, line_no, values)
            data.append(values)
    if not data:
        raise DemoError(f"{path}:2: no samples after the header")
    a = np.array(data)
    return Demo(path.stem, a[:, 0], a[:, 1:4], a[:, 4:7], a[:, 7:10])


def write_csv(path, demo):
    """Writes one demonstration atomically."""
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(COLUMNS)
    for k in range(len(demo.time_s)):
        w.writerow(
            [f"{demo.time_s[k]:.4f}"] + [repr(float(v)) for v in (*demo.shoulder[k], *demo.elbow[k], *demo.hand[k])]
        )
    atomic.write_text(path, buf.getvalue(), newline="")


@dataclasses.dataclass
class DoorTask:
    hinge_xy_m: tuple = (0.55, 0.35)  # door hinge axis in O (vertical)
    radius_m: float = 0.30  # hinge to handle
    handle_z_m: float = 0.45  # handle height in O
    opening_rad: float = math.radians(60.0)
    duration_s: float = 4.0


@dataclasses.dataclass
class Person:
    """A standing adult opening the door (fractions of stature: Winter 2009, after Drillis and Contini 1966)."""

    height_m: float = 1.75  # body height (stature)
    front_m: float = 0.40  # shoulder in front of the closed door's plane, on the side it opens to
    lateral_m: float = 0.15  # shoulder beyond the closed handle along the panel, away from the hinge
    swivel_rad: float = math.radians(30.0)  # elbow turned about the shoulder-hand axis from its lowest point
    handle_above_floor_m: float = 1.05  # DIN 18101
    shoulder_jitter_m: float = 0.02  # per trial, uniform in each axis
    swivel_jitter_rad: float = math.radians(5.0)
    duration_jitter: float = 0.1  # per trial, relative

    @property
    def upper_arm_m(self):
        return 0.186 * self.height_m

    @property
    def forearm_m(self):
        """Elbow to the grip: forearm plus 0.4 of the hand."""
        return (0.146 + 0.4 * 0.108) * self.height_m

    def shoulder_m(self, task):
        """The shoulder in O for this door: in front of its closed plane, beside its handle, at 0.818 H."""
        hinge = np.asarray(task.hinge_xy_m, float)
        handle0 = handle_path(task, np.zeros(1), 1.0)[0]
        panel = (handle0[:2] - hinge) / task.radius_m  # hinge -> handle, door closed
        opens = np.array([-panel[1], panel[0]])  # where the handle goes first
        if np.dot(handle_path(task, np.array([0.5]), 1.0)[0][:2] - handle0[:2], opens) < 0:
            opens = -opens
        xy = handle0[:2] + self.front_m * opens + self.lateral_m * panel
        z = task.handle_z_m - self.handle_above_floor_m + 0.818 * self.height_m
        return np.array([xy[0], xy[1], z])


def add_person_arguments(ap):
    """The demonstrator's stance as command-line options (teach, door_experiment); person_from(args) reads them."""
    p = Person()
    ap.add_argument(
        "--height",
        type=float,
        default=p.height_m,
        help="the demonstrator's body height [m]; segment lengths and shoulder height follow it (default: %(default)s)",
    )
    ap.add_argument(
        "--front",
        type=float,
        default=p.front_m,
        help="shoulder in front of the closed door's plane, on its opening side [m] (default: %(default)s)",
    )
    ap.add_argument(
        "--lateral",
        type=float,
        default=p.lateral_m,
        help="shoulder beyond the closed handle along the panel, away from the hinge [m] (default: %(default)s)",
    )
    ap.add_argument(
        "--swivel-deg",
        type=float,
        default=math.degrees(p.swivel_rad),
        help="elbow swivel from its lowest point [deg] (default: %(default)s)",
    )
    ap.add_argument(
        "--handle-above-floor",
        type=float,
        default=p.handle_above_floor_m,
        help="the handle's height above the floor the person stands on [m] (default: %(default)s)",
    )


def person_arguments_error(a):
    """What is out of an adult's range in the stance options, or None."""
    for name, v, lo, hi in (
        ("--height", a.height, 1.4, 2.1),
        ("--front", a.front, 0.0, 1.0),
        ("--lateral", a.lateral, -0.5, 1.0),
        ("--handle-above-floor", a.handle_above_floor, 0.6, 1.4),
    ):
        if not (lo <= v <= hi):
            return f"{name} must be in [{lo}, {hi}] m (an adult standing at a door), got {v}"
    return None


def person_from(a):
    return Person(
        height_m=a.height,
        front_m=a.front,
        lateral_m=a.lateral,
        swivel_rad=math.radians(a.swivel_deg),
        handle_above_floor_m=a.handle_above_floor,
    )


def person_argv(a):
    """The stance options again, to pass on to teach."""
    return [
        "--height",
        repr(a.height),
        "--front",
        repr(a.front),
        "--lateral",
        repr(a.lateral),
        "--swivel-deg",
        repr(a.swivel_deg),
        "--handle-above-floor",
        repr(a.handle_above_floor),
    ]


def handle_path(task, t, duration_s):
    s = np.clip(t / duration_s, 0.0, 1.0)
    phi = task.opening_rad * (10 * s**3 - 15 * s**4 + 6 * s**5)
    hx, hy = task.hinge_xy_m
    return np.stack(
        [hx - task.radius_m * np.sin(phi), hy - task.radius_m * np.cos(phi), np.full_like(phi, task.handle_z_m)], axis=1
    )


def elbow_positions(shoulder, hand, upper_m, fore_m, swivel_rad):
    """Elbow on the circle allowed by the segment lengths, swivel measured from straight down."""
    d_vec = hand - shoulder
    d = np.linalg.norm(d_vec, axis=1)
    if np.any(d >= upper_m + fore_m) or np.any(d <= abs(upper_m - fore_m)):
        worst = float(d.max())
        raise DemoError(
            f"the hand is {worst:.3f} m from the shoulder but the arm reaches "
            f"{upper_m + fore_m:.3f} m: stand closer (--front, --lateral), taller (--height) or move the door "
            f"(--hinge, --door-radius)"
        )
    u = d_vec / d[:, None]
    a = (upper_m**2 - fore_m**2 + d**2) / (2 * d)
    rho = np.sqrt(upper_m**2 - a**2)
    down = np.array([0.0, 0.0, -1.0])
    # "lowest point" is undefined for a vertical arm: measure the swivel from -x (behind) there instead
    ref = np.where((np.abs(u @ down) > 0.99)[:, None], np.array([-1.0, 0.0, 0.0]), down)
    e1 = ref - np.sum(u * ref, axis=1)[:, None] * u
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(u, e1)
    return shoulder + a[:, None] * u + rho[:, None] * (np.cos(swivel_rad) * e1 + np.sin(swivel_rad) * e2)


def synthesise(n_demos=5, rate_hz=100.0, seed=1, task=None, person=None):
    task = task or DoorTask()
    person = person or Person()
    rng = np.random.default_rng(seed)
    demos = []
    base = person.shoulder_m(task)
    for i in range(n_demos):
        T = task.duration_s * (1 + rng.uniform(-person.duration_jitter, person.duration_jitter))
        t = np.arange(0.0, T + 0.5 / rate_hz, 1.0 / rate_hz)
        hand = handle_path(task, t, T)
        shoulder = np.tile(base + rng.uniform(-1, 1, 3) * person.shoulder_jitter_m, (len(t), 1))
        swivel = person.swivel_rad + rng.uniform(-1, 1) * person.swivel_jitter_rad
        elbow = elbow_positions(shoulder, hand, person.upper_arm_m, person.forearm_m, swivel)
        demos.append(Demo(f"demo_{i + 1:02d}", t, shoulder, elbow, hand))
    return demos
