"""The firmware's GMR (varimp_math gmr / gmr-raw) against a direct numpy implementation of paper 1's
eqs. 11-13, on random models and on a scikit-learn-trained one; SPD far from the data; malformed model
files refused with a message naming the file, the line and the fault."""

import subprocess

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal
from sklearn.mixture import GaussianMixture

from conftest import ROOT, random_model, resealed
from varimp_tools import gmr_model

MATH = ROOT / "build" / "bin" / "varimp_math"


def numpy_gmr(model, x):
    """eqs. 11-13: weights h_k and the conditional mean of the output given x."""
    D = model.input_dim
    logw = np.array(
        [
            np.log(w) + multivariate_normal(m[:D], S[:D, :D]).logpdf(x)
            for w, m, S in zip(model.weights, model.means, model.covariances)
        ]
    )
    h = np.exp(logw - logsumexp(logw))
    y = sum(
        hk * (m[D:] + S[D:, :D] @ np.linalg.solve(S[:D, :D], x - m[:D]))
        for hk, m, S in zip(h, model.means, model.covariances)
    )
    return y, h


def chol_to_cds(y):
    L = np.array([[y[0], 0, 0], [y[1], y[2], 0], [y[3], y[4], y[5]]])
    return L @ L.T


def run(args, X):
    lines = "".join(" ".join(repr(float(v)) for v in x) + "\n" for x in X)
    return subprocess.run([str(MATH), *args], input=lines, capture_output=True, text=True, timeout=120)


def outputs(path, X, raw):
    p = run(["gmr-raw" if raw else "gmr", "--model", str(path)], X)
    assert p.returncode == 0, p.stderr
    return np.array([[float(v) for v in line.split()] for line in p.stdout.splitlines()])


def compare(model, path, X):
    raw = outputs(path, X, raw=True)
    cds = outputs(path, X, raw=False)
    worst = 0.0
    for x, r, c in zip(X, raw, cds):
        y, h = numpy_gmr(model, x)
        worst = max(worst, np.max(np.abs(r[:6] - y)) / np.max(np.abs(y)))
        assert np.max(np.abs(r[6:] - h)) <= 1e-9
        ref = chol_to_cds(y)
        if min(y[0], y[2], y[5]) > model.l_diag_min:  # the L_ii floor inactive
            lam = np.linalg.eigvalsh(ref)
            if lam.max() <= model.eig_max and lam.max() / lam.min() <= model.cond_max:  # floors inactive
                worst = max(worst, np.max(np.abs(c - ref.reshape(9))) / np.max(np.abs(ref)))
    assert worst < 1e-9, worst
    return worst


@pytest.mark.parametrize("K, D", [(1, 3), (3, 3), (7, 3), (4, 1), (5, 6)])
def test_random_models_match_numpy(tmp_path, K, D):
    rng = np.random.default_rng(K * 10 + D)
    model = random_model(rng, K, D)
    path = tmp_path / "model.gmr"
    gmr_model.write(path, model)
    near = np.array([model.means[rng.integers(K)][:D] + rng.normal(0, 0.1, D) for _ in range(500)])
    far = rng.uniform(-3, 3, size=(500, D))
    compare(model, path, np.vstack([near, far]))


def test_sklearn_trained_model_matches_numpy(tmp_path):
    rng = np.random.default_rng(5)
    # a hand moving on an arc with a smoothly turning stiffness geometry
    t = rng.uniform(0, np.pi / 2, 4000)
    pos = np.c_[0.6 + 0.4 * np.cos(t), 0.4 * np.sin(t), 0.3 + 0.01 * rng.normal(size=t.size)]
    chol = np.c_[0.9 - 0.3 * np.sin(t), 0.2 * np.cos(t), 0.5 + 0.1 * t, 0.05 * t, -0.1 * np.sin(2 * t), 0.3 + 0 * t]
    data = np.c_[pos, chol + 0.01 * rng.normal(size=chol.shape)]
    gmm = GaussianMixture(n_components=5, covariance_type="full", tol=1e-4, reg_covar=1e-6, random_state=0).fit(data)
    model = gmr_model.from_sklearn(gmm, ["px_m", "py_m", "pz_m"], l_diag_min=1e-3, cond_max=1e3, eig_max=100.0)
    path = tmp_path / "trained.gmr"
    gmr_model.write(path, model)
    along = pos[rng.choice(len(pos), 500)]
    off = along + rng.normal(0, 0.2, size=along.shape)
    compare(model, path, np.vstack([along, off]))


def test_spd_and_bounded_ten_sigma_outside(tmp_path):
    rng = np.random.default_rng(9)
    model = random_model(rng, 4)
    model.cond_max, model.eig_max = 1e3, 50.0
    path = tmp_path / "m.gmr"
    gmr_model.write(path, model)
    X = []
    for _ in range(500):
        k = rng.integers(4)
        lam, V = np.linalg.eigh(model.covariances[k][:3, :3])
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        X.append(model.means[k][:3] + 10 * V @ (np.sqrt(lam) * u) * rng.uniform(1, 3))
    for c in outputs(path, np.array(X), raw=False):
        C = c.reshape(3, 3)
        assert np.allclose(C, C.T, atol=1e-12 * np.abs(C).max())
        lam = np.linalg.eigvalsh(C)
        assert lam.min() > 0 and lam.max() <= 50.0 * (1 + 1e-9) and lam.max() / lam.min() <= 1e3 * (1 + 1e-6)


@pytest.mark.parametrize(
    "mutate, why",
    [
        (lambda t: t[: len(t) // 2], "no 'crc32"),  # truncated
        (lambda t: t.replace("weight 0.", "weight 1.", 1), "checksum mismatch"),  # edited, not resealed
        (lambda t: resealed(t.replace("mean ", "mean 0.5 ", 1)), "'mean' has more than 9"),  # wrong dimensions
        (lambda t: resealed(t.replace("input_dim 3", "input_dim 2", 1)), "names more inputs"),  # wrong dimensions
        (lambda t: resealed(t.replace("mean ", "mean x", 1)), "is not a number"),  # non-numeric
        (lambda t: resealed(t.replace("varimp-gmr 1", "varimp-gmr 2", 1)), "version"),
        (lambda t: resealed(t.replace("components 2", "components 3", 1)), "'component' was expected"),
        (lambda t: "hello\n", "no 'crc32"),
        (lambda t: resealed(t.replace("weight 0.", "weight 0.0", 1)), "do not sum to 1"),
        # found by make fuzz: an integer beyond int's range was cast before the range check (undefined behaviour)
        (
            lambda t: resealed(t.replace("input_dim 3", "input_dim 18032556115027601", 1)),
            "must be an integer in [1, 6]",
        ),
        (lambda t: resealed(t.replace("components 2", "components -1e300", 1)), "must be an integer in [1, 16]"),
    ],
)
def test_malformed_models_are_refused(tmp_path, mutate, why):
    rng = np.random.default_rng(1)
    model = random_model(rng, 2)
    text = gmr_model.dumps(model)
    path = tmp_path / "bad.gmr"
    path.write_text(mutate(text))
    p = run(["gmr", "--model", str(path)], [[0.1, 0.2, 0.3]])
    assert p.returncode == 1
    assert str(path) in p.stderr and why in p.stderr, p.stderr
    assert p.stdout == ""


def test_nan_and_non_spd_named_with_component(tmp_path):
    rng = np.random.default_rng(2)
    model = random_model(rng, 2)
    text = gmr_model.dumps(model)
    lines = text.splitlines(keepends=True)
    cov_line = [i for i, l in enumerate(lines) if l.startswith("covariance")][1]
    vals = lines[cov_line].split()[1:]
    vals[0] = "-1"  # S11 < 0: not positive definite
    lines[cov_line] = "covariance " + " ".join(vals) + "\n"
    path = tmp_path / "nonspd.gmr"
    path.write_text(resealed("".join(lines)))
    p = run(["gmr", "--model", str(path)], [[0, 0, 0]])
    assert p.returncode == 1 and "component 2" in p.stderr and "positive definite" in p.stderr, p.stderr
    vals[0] = "nan"
    lines[cov_line] = "covariance " + " ".join(vals) + "\n"
    path.write_text(resealed("".join(lines)))
    p = run(["gmr", "--model", str(path)], [[0, 0, 0]])
    assert p.returncode == 1 and "not finite" in p.stderr and f":{cov_line + 1}:" in p.stderr, p.stderr


def test_writer_refuses_bad_models_and_leaves_no_file(tmp_path):
    rng = np.random.default_rng(3)
    model = random_model(rng, 2)
    model.covariances[0][0, 0] = -1.0
    path = tmp_path / "never.gmr"
    with pytest.raises(np.linalg.LinAlgError):
        gmr_model.write(path, model)
    assert list(tmp_path.iterdir()) == []
