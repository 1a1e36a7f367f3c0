"""GMR of paper 1 (eqs. 11-13) in numpy, on a gmr_model.GmrModel: the Python reference for the firmware's
GMR (firmware/laws/gmr.h), with the same SPD floors. Inputs (N, D); outputs (N, 6) or CDS (N, 3, 3)."""

import numpy as np
from scipy.special import logsumexp

from .arm_stiffness import vech_to_cds


def regress(model, X):
    """Weights h (N, K) and the conditional means y (N, 6): eqs. 11-13, log-sum-exp weights."""
    X = np.atleast_2d(np.asarray(X, float))
    D = model.input_dim
    mu_x, mu_y = model.means[:, :D], model.means[:, D:]
    Sxx, Syx = model.covariances[:, :D, :D], model.covariances[:, D:, :D]
    Sxx_inv = np.linalg.inv(Sxx)
    logdet = np.linalg.slogdet(Sxx)[1]
    dx = X[:, None, :] - mu_x[None]  # (N, K, D)
    maha = np.einsum("nki,kij,nkj->nk", dx, Sxx_inv, dx)
    logw = np.log(model.weights) - 0.5 * logdet - 0.5 * D * np.log(2 * np.pi) - 0.5 * maha
    h = np.exp(logw - logsumexp(logw, axis=1, keepdims=True))
    A = np.einsum("kij,kjl->kil", Syx, Sxx_inv)  # (K, 6, D)
    cond = mu_y[None] + np.einsum("kij,nkj->nki", A, dx)  # (N, K, 6)
    return h, np.einsum("nk,nki->ni", h, cond)


def cds(model, X):
    """CDS with the firmware's floors: L_ii >= l_diag_min, eigenvalues in [lambda_max / cond_max, eig_max]."""
    _, y = regress(model, X)
    y = y.copy()
    for i in (0, 2, 5):
        y[:, i] = np.maximum(y[:, i], model.l_diag_min)
    C = vech_to_cds(y)
    lam, V = np.linalg.eigh(C)
    lam = np.minimum(lam, model.eig_max)
    lam = np.maximum(lam, lam.max(axis=1, keepdims=True) / model.cond_max)
    return np.einsum("nij,nj,nkj->nik", V, lam, V)
