"""Training of paper 1 (Section II-A.2, III): CDS along every demonstration, vectorised by Cholesky, and a
GMM on [hand position; chol(CDS)] by EM (scikit-learn, full covariances), stopping when the average
log-likelihood gains less than 1e-4 (the paper's criterion), with reg_covar regularisation.

K is chosen from the curve of converged average log-likelihood against K (the paper: "decided by the
gradient of converged average log-likelihood ... with respect to accumulative values of K"): the smallest
K after which one more component adds less than `knee` (default 10 %) of what the second one added.
"""

import time

import numpy as np
from sklearn.mixture import GaussianMixture

from . import arm_stiffness, gmr_model

INPUT_NAMES = ["px_m", "py_m", "pz_m"]
JOINT_DIM = 9


class TrainingError(ValueError):
    pass


def dataset(demos, alpha1=arm_stiffness.ALPHA1, alpha2=arm_stiffness.ALPHA2):
    """(N, 9) rows [hand xyz; chol(CDS)] over all demonstrations."""
    rows = []
    for d in demos:
        try:
            C, _, _ = arm_stiffness.cds(d.shoulder, d.elbow, d.hand, alpha1, alpha2)
        except arm_stiffness.PostureError as e:
            raise TrainingError(f"{d.name}: {e}") from None
        rows.append(np.hstack([d.hand, arm_stiffness.chol_vech(C)]))
    return np.vstack(rows)


def min_samples(k):
    """Each full-covariance component needs at least dim + 1 points to be non-degenerate."""
    return k * (JOINT_DIM + 1)


def fit(X, k, seed=0, reg_covar=1e-6, tol=1e-4, max_iter=500):
    if len(X) < min_samples(k):
        raise TrainingError(
            f"{len(X)} samples, but K = {k} components need at least {min_samples(k)} "
            f"(K x (9 + 1)): record longer or more demonstrations, or lower K"
        )
    gmm = GaussianMixture(
        n_components=k,
        covariance_type="full",
        tol=tol,
        reg_covar=reg_covar,
        max_iter=max_iter,
        random_state=seed,
        init_params="kmeans",
    )
    gmm.fit(X)
    return gmm


def sweep(X, k_max=10, seed=0, show_progress=True):
    """[(K, converged average log-likelihood, iterations, seconds)] for K = 1..k_max."""
    from varimp_tools.progress import Progress

    curve = []
    with Progress(k_max if show_progress else 0, "K", "GMM sweep over K") as bar:
        for k in range(1, k_max + 1):
            t0 = time.perf_counter()
            g = fit(X, k, seed)
            curve.append((k, float(g.score(X)), int(g.n_iter_), time.perf_counter() - t0))
            bar.step()
    return curve


def choose_k(curve, knee=0.1):
    ll = np.array([c[1] for c in curve])
    if len(ll) < 2:
        return curve[0][0]
    gains = np.diff(ll)
    first = gains[0] if gains[0] > 0 else np.max(np.abs(gains))
    for i, g in enumerate(gains):
        if g < knee * first:
            return curve[i][0]
    return curve[-1][0]


def floors_from_data(X):
    """SPD floors for the exported model from the CDS seen in training (see firmware/laws/gmr.h)."""
    C = arm_stiffness.vech_to_cds(X[:, 3:])
    lam = np.linalg.eigvalsh(C)
    diag = X[:, [3, 5, 8]]
    return dict(
        l_diag_min=0.5 * float(diag.min()),
        cond_max=max(10.0, 2.0 * float((lam[:, -1] / lam[:, 0]).max())),
        eig_max=2.0 * float(lam.max()),
    )


def to_model(gmm, X):
    return gmr_model.from_sklearn(gmm, INPUT_NAMES, **floors_from_data(X))
