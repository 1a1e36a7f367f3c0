"""Every file loader against the same four kinds of bad input: truncated, corrupted (bytes that are not
text), mistyped, out of range. Each refusal must exit 1, print nothing on stdout, name the file and what is
wrong on stderr, and leave the folder it ran in exactly as it was (nothing written, not even in part).

Loaders and the program that runs each, as a user would:
  controller config    varimp_ctrl --config F --check
  GMR model            varimp_math gmr --model F           (varimp_ctrl loads it with the same C loader)
  scene                varimp_plant --scene F --check
  URDF                 varimp_plant --urdf F
  CSV demonstrations   python -m varimp_tools.teach --demos DIR --out OUT
  CSV push profile     python -m varimp_tools.push --interface socketcan --channel vcan0 csv F
                       (a good file gets past the loader to the bus, which this host may not have)
The LQR gain table has no file: varimp_ctrl computes it at start from dt and the q/r range and checks it.

A TOML file cut at a line end, or inside a number, can still be a valid, shorter file (TOML has no length or
checksum): the truncated cases cut inside an array or a string, which the parser must refuse. The model file
carries a CRC-32, so any cut of it is refused; a CSV file cut inside a row is refused, one cut at a row's
end is a shorter demonstration."""

import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, random_model, resealed
from varimp_tools import demonstrations, gmr_model

BIN = ROOT / "build" / "bin"
URDF = (ROOT / "sim_plant" / "models" / "panda.urdf").read_text()
CONFIG = (ROOT / "firmware" / "app" / "configs" / "paper2" / "field_nonrep_adaptive.toml").read_text()
SCENE = (ROOT / "sim_plant" / "scenes" / "carving.toml").read_text()


def model_text(tmp_path):
    return gmr_model.dumps(random_model(np.random.default_rng(5), 2))


def demo_csv(tmp_path):
    path = tmp_path / "synthesised.csv"
    demonstrations.write_csv(path, demonstrations.synthesise(1)[0])
    text = path.read_text()
    path.unlink()
    return text


def cut_after(text, marker):
    """text up to and including marker (which must occur): a cut inside a value."""
    assert marker in text, marker
    return text[: text.index(marker) + len(marker)]


def garbage(text, marker):
    """bytes that are not UTF-8 (and a NUL) in place of marker's first occurrence."""
    assert marker in text, marker
    i = text.index(marker)
    return text[:i].encode() + b"\x00\xff\xfe\x80" + text[i + len(marker) :].encode()


def replace(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def urdf_mass(link, value):
    i = URDF.index('mass value="', URDF.index(f'<link name="{link}"'))
    j = URDF.index('"', i + len('mass value="'))
    return URDF[:i] + f'mass value="{value}' + URDF[j:]


def csv_rows(t):
    lines = t.splitlines(keepends=True)
    return lines[0], lines[1:]


def mistype_csv(t):
    head, rows = csv_rows(t)
    cells = rows[3].split(",")
    cells[0] = "fast"
    return head + "".join(rows[:3]) + ",".join(cells) + "".join(rows[4:])


def far_hand(t):
    """row 5's hand 2 m further along x: still within reach of the base, but no forearm is 2 m long."""
    head, rows = csv_rows(t)
    cols = [c.strip() for c in head.split(",")]
    cells = rows[4].rstrip("\n").split(",")
    k = cols.index("hand_x_m")
    cells[k] = repr(float(cells[k]) + 2.0)
    return head + "".join(rows[:4]) + ",".join(cells) + "\n" + "".join(rows[5:])


# loader -> (the good file's text or a callable making it, its name, how to run on path p in folder d,
#            {kind: (mutation of the good text, what stderr must say)})
LOADERS = {
    "config": (
        CONFIG,
        "ctrl.toml",
        lambda p, d: [str(BIN / "varimp_ctrl"), "--config", str(p), "--check"],
        {
            "truncated": (lambda t: cut_after(t, '\nlaw = "adap'), ":16:12: Error while parsing string"),
            "corrupted": (lambda t: garbage(t, "5.0"), ":14:10: Encountered invalid utf-8"),
            "mistyped": (lambda t: replace(t, "B_Ns_m = 5.0", 'B_Ns_m = "5"'), ":14: guided.B_Ns_m: must be a number"),
            "out_of_range": (
                lambda t: replace(t, "B_Ns_m = 5.0", "B_Ns_m = -5.0"),
                "guided.B_Ns_m: -5 is outside [0, 1000] Ns/m",
            ),
        },
    ),
    "model": (
        model_text,
        "door.gmr",
        lambda p, d: [str(BIN / "varimp_math"), "gmr", "--model", str(p)],
        {
            "truncated": (lambda t: t[: len(t) * 2 // 3], "no 'crc32"),
            "corrupted": (lambda t: garbage(t, "covariance"), "checksum mismatch"),
            "mistyped": (lambda t: resealed(replace(t, "weight 0.", "weight six.")), "'weight' value 1: 'six."),
            "out_of_range": (
                lambda t: resealed(replace(t, "components 2", "components 99")),
                "must be an integer in [1, 16]",
            ),
        },
    ),
    "scene": (
        SCENE,
        "carving.toml",
        lambda p, d: [str(BIN / "varimp_plant"), "--scene", str(p), "--check"],
        {
            "truncated": (lambda t: cut_after(t, 'target = "ei'), "Error while parsing string"),
            "corrupted": (lambda t: garbage(t, "20000.0"), ":8:17: Encountered invalid utf-8"),
            "mistyped": (lambda t: replace(t, "mu = 0.3", 'mu = "0.3"'), ":11: contact.mu: must be a number"),
            "out_of_range": (
                lambda t: replace(t, "stiffness_N_m = 20000.0", "stiffness_N_m = 1e12"),
                "contact.stiffness_N_m: 1e+12 is outside",
            ),
        },
    ),
    "urdf": (
        URDF,
        "arm.urdf",
        lambda p, d: [str(BIN / "varimp_plant"), "--urdf", str(p)],
        {
            "truncated": (lambda t: t[: len(t) // 2], "not a valid URDF"),
            "corrupted": (lambda t: garbage(t, "<inertial>"), "not a valid URDF"),
            "mistyped": (
                lambda t: urdf_mass("panda_link3", "heavy"),
                "mass [heavy] is not a float; Could not parse inertial element for Link [panda_link3]",
            ),
            "out_of_range": (
                lambda t: urdf_mass("panda_link0", "-3.0"),
                "link 'panda_link0': <inertial> mass or inertia is not a finite non-negative",
            ),
        },
    ),
    "demonstrations": (
        demo_csv,
        "demos/a.csv",
        lambda p, d: [
            sys.executable,
            "-m",
            "varimp_tools.teach",
            "--demos",
            str(p.parent),
            "--out",
            str(d / "out"),
            "--quiet",
            "--k-max",
            "3",
            "--varimp-math",
            str(BIN / "varimp_math"),
        ],
        {
            "truncated": (lambda t: t[: t.index("\n", len(t) // 2) - 8], "row ends before column"),
            "corrupted": (lambda t: garbage(t, t.splitlines()[3][:12]), ":4: byte 0xff is not UTF-8 text"),
            "mistyped": (mistype_csv, "'fast' in column 'time_s' is not a number"),
            "out_of_range": (far_hand, "the forearm (elbow-hand) is"),
        },
    ),
    "push_profile": (
        lambda tmp: "t_s,fx_N,fy_N,fz_N\n0,0,5,0\n0.05,0,5,0\n",
        "push.csv",
        lambda p, d: [
            sys.executable,
            "-m",
            "varimp_tools.push",
            "--interface",
            "socketcan",
            "--channel",
            "vcan0",
            "csv",
            str(p),
        ],
        {
            "truncated": (lambda t: t[: t.rindex(",")], ":3: need t_s, fx_N, fy_N, fz_N"),
            "corrupted": (lambda t: garbage(t, "0.05"), ":3: byte 0xff is not UTF-8 text"),
            "mistyped": (lambda t: replace(t, "0,0,5,0", "0,0,five,0"), ":2: not a number"),
            "out_of_range": (
                lambda t: replace(t, "0.05,0,5,0", "0.05,0,5000,0"),
                ":3: need 0 <= t_s <= 3600 and |force| <= 500 N",
            ),
        },
    ),
}


def snapshot(folder):
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")}


def run(loader, text, tmp_path):
    _, name, argv, _ = LOADERS[loader]
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    before = snapshot(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "tools")}
    out = subprocess.run(
        argv(path, tmp_path),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        errors="replace",
        timeout=120,
        env=env,
        stdin=subprocess.DEVNULL,
    )
    return path, out, before, snapshot(tmp_path)


def good_text(loader, tmp_path):
    good = LOADERS[loader][0]
    return good(tmp_path) if callable(good) else good


@pytest.mark.parametrize("loader", list(LOADERS))
def test_the_good_file_is_taken(loader, tmp_path):
    """The baseline each mutation starts from loads (so a refusal below is the mutation's doing)."""
    path, out, _, _ = run(loader, good_text(loader, tmp_path), tmp_path)
    if loader == "push_profile" and out.returncode == 1:  # past the file, no CAN on this host
        assert "cannot open socketcan channel vcan0" in out.stderr and str(path) not in out.stderr, out.stderr
        return
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize("kind", ["truncated", "corrupted", "mistyped", "out_of_range"])
@pytest.mark.parametrize("loader", list(LOADERS))
def test_bad_file_is_refused_naming_it_and_writes_nothing(loader, kind, tmp_path):
    mutate, message = LOADERS[loader][3][kind]
    path, out, before, after = run(loader, mutate(good_text(loader, tmp_path)), tmp_path)
    print(f"{loader}, {kind}: {out.stderr.strip().splitlines()[-1] if out.stderr.strip() else '(nothing)'}")
    assert out.returncode == 1, (out.returncode, out.stderr)
    assert out.stdout == "", out.stdout
    assert str(path) in out.stderr and message in out.stderr, out.stderr
    assert after == before, sorted(set(after) ^ set(before))
