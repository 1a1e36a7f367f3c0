"""The GMR model file the controller loads (format: firmware/laws/gmr_model.h), written and read here.

A model is K Gaussian components over [input (D values); vech-rowwise lower Cholesky factor of CDS
(L11 L21 L22 L31 L32 L33)], with the SPD floors the firmware applies (l_diag_min, cond_max, eig_max).
Files are written atomically: a failed write leaves no partial file.
"""

import dataclasses
import zlib

import numpy as np

from . import atomic

FORMAT, VERSION, OUTPUT_DIM = "varimp-gmr", 1, 6


@dataclasses.dataclass
class GmrModel:
    weights: np.ndarray  # (K,)
    means: np.ndarray  # (K, D + 6)
    covariances: np.ndarray  # (K, D + 6, D + 6)
    input_names: list  # D names, e.g. ["px_m", "py_m", "pz_m"]
    l_diag_min: float = 1e-3
    cond_max: float = 1e3
    eig_max: float = 100.0

    @property
    def input_dim(self):
        return len(self.input_names)

    def validate(self):
        K, dj = self.means.shape
        if dj != self.input_dim + OUTPUT_DIM:
            raise ValueError(f"means have {dj} columns, expected input_dim + 6 = {self.input_dim + OUTPUT_DIM}")
        if self.weights.shape != (K,) or self.covariances.shape != (K, dj, dj):
            raise ValueError("weights, means and covariances disagree on K or dimensions")
        if not (1 <= K <= 16 and 1 <= self.input_dim <= 6):
            raise ValueError(f"K = {K} must be in 1..16 and input_dim = {self.input_dim} in 1..6")
        for name, a in (("weights", self.weights), ("means", self.means), ("covariances", self.covariances)):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} hold NaN or Inf")
        if np.any(self.weights <= 0) or abs(self.weights.sum() - 1.0) > 1e-9:
            raise ValueError("weights must be positive and sum to 1")
        for k, S in enumerate(self.covariances):
            if not np.allclose(S, S.T, rtol=0, atol=1e-12 * np.abs(S).max()):
                raise ValueError(f"covariance of component {k + 1} is not symmetric")
            np.linalg.cholesky(S)  # raises LinAlgError unless SPD


def _num(x):
    return repr(float(x))


def dumps(model):
    model.validate()
    dj = model.input_dim + OUTPUT_DIM
    lines = [
        f"{FORMAT} {VERSION}",
        f"input_dim {model.input_dim}",
        "input " + " ".join(model.input_names),
        "output chol_lower_rowwise",
        f"components {len(model.weights)}",
        f"l_diag_min {_num(model.l_diag_min)}",
        f"cond_max {_num(model.cond_max)}",
        f"eig_max {_num(model.eig_max)}",
    ]
    for k in range(len(model.weights)):
        S = 0.5 * (model.covariances[k] + model.covariances[k].T)  # exactly symmetric in the file
        lines += [
            f"component {k + 1}",
            f"weight {_num(model.weights[k])}",
            "mean " + " ".join(_num(v) for v in model.means[k]),
            "covariance " + " ".join(_num(v) for v in S.reshape(dj * dj)),
        ]
    body = "\n".join(lines) + "\n"
    return body + f"crc32 {zlib.crc32(body.encode()):08x}\n"


def write(path, model):
    """Writes the model to path atomically (validated first: a bad model writes nothing)."""
    atomic.write_text(path, dumps(model))


def from_sklearn(gmm, input_names, **floors):
    """A GmrModel from a fitted sklearn.mixture.GaussianMixture with covariance_type='full'."""
    if gmm.covariance_type != "full":
        raise ValueError("the GMR model needs full covariances (covariance_type='full')")
    return GmrModel(
        np.asarray(gmm.weights_, float),
        np.asarray(gmm.means_, float),
        np.asarray(gmm.covariances_, float),
        list(input_names),
        **floors,
    )
