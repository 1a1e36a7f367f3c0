import pathlib
import subprocess
import zlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]  # varimp_tools and the LCM types come from the venv (make)
URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
PLANT_PROBE = ROOT / "build" / "tests" / "plant_probe"
ENGINES = ("ode", "mujoco")  # varimp_plant --engine


def plant_probe(lines, engine="ode"):
    """tests/plant/plant_probe's answers to lines (its "ok" lines left out), stepped by engine."""
    text = f"engine {engine}\n" + "".join(lines)
    p = subprocess.run([str(PLANT_PROBE), str(URDF)], input=text, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    answers = p.stdout.splitlines()
    assert answers[0] == "ok"
    return [np.array([float(v) for v in line.split()]) for line in answers[1:] if line != "ok"]


def assert_refused(run, path, text, message):
    """Writes text to path, runs run(path): exit 1, nothing on stdout, stderr naming the file and saying message."""
    path.write_text(text)
    out = run(path)
    assert out.returncode == 1 and out.stdout == "", out
    assert str(path) in out.stderr and message in out.stderr, out.stderr


def random_model(rng, K, D=3):
    """A random, valid GMR model (varimp_tools.gmr_model.GmrModel) over D inputs and the 6 Cholesky outputs."""
    from varimp_tools import gmr_model

    dj = D + 6
    means, covs = [], []
    for _ in range(K):
        mean = np.concatenate([rng.uniform(-0.5, 0.5, D), [0.8, 0.1, 0.7, -0.1, 0.2, 0.5] + rng.normal(0, 0.05, 6)])
        A = rng.normal(size=(dj, dj)) * 0.1
        covs.append(A @ A.T + 0.01 * np.eye(dj))
        means.append(mean)
    names = ["px_m", "py_m", "pz_m"] if D == 3 else [f"x{i + 1}" for i in range(D)]
    return gmr_model.GmrModel(
        rng.dirichlet(np.ones(K)), np.array(means), np.array(covs), names, l_diag_min=1e-4, cond_max=1e4, eig_max=1e3
    )


def resealed(text):
    """A model file's text with its crc32 line recomputed: an edit that passes the checksum."""
    body = text[: text.rindex("crc32 ")]
    return body + f"crc32 {zlib.crc32(body.encode()):08x}\n"
