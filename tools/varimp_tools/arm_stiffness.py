"""Human-arm endpoint stiffness model of paper 1 (eqs. 1-4), vectorised over samples.

    l = hand - shoulder,  r = elbow - shoulder,  n = r x l                           (eq. 1)
    V = [l/|l|, (r x l) x l / |(r x l) x l|, (r x l)/|r x l|]                       (eq. 3)
    D_s = Diag(1, alpha1 / d1, alpha2 * d2),  d1 = |l|,  d2 = |r x l| / |l|         (eq. 4, corrected)
    CDS = V D_s V^T,  K_c = A_cc CDS                                                (eq. 2)

Eq. 4 is printed as Diag(1, alpha1/d1, alpha2/d2) in the paper. Its own text says the minor/major ratio is
*proportional* to d2 (the elbow's distance from the shoulder-hand line) and Fig. 2 makes n the minor axis;
with alpha2 = 2.7118 and d2 of a few centimetres alpha2/d2 would be far above 1 and n would become the
major axis. alpha2 * d2 is the only reading consistent with both, and is what is implemented here.
Positions in metres; the CDS is dimensionless (its major eigenvalue is 1).

The order major (1) > median (alpha1/d1) > minor (alpha2 d2) holds exactly when d1 d2 < alpha1/alpha2,
and d1 d2 = |r x l| is twice the area of the arm triangle, at most L_upper L_fore. So with the default
alphas (alpha1/alpha2 = 0.0903 m^2) the order holds in every posture of an arm whose segment lengths
multiply to less than 0.0903 m^2 (e.g. upper arm 0.30 m, forearm to the grip 0.28 m), and the median
also stays below 1 for any hand at least alpha1 = 0.245 m from the shoulder.
"""

import numpy as np

ALPHA1, ALPHA2 = 0.2450, 2.7118


class PostureError(ValueError):
    """A posture for which the model is undefined (hand on the shoulder, arm fully stretched)."""


def principal_axes(shoulder, elbow, hand):
    """V (N, 3, 3) with columns major, median, minor, and d1, d2 (N,) [m]."""
    shoulder, elbow, hand = (np.atleast_2d(np.asarray(a, float)) for a in (shoulder, elbow, hand))
    l = hand - shoulder
    r = elbow - shoulder
    n = np.cross(r, l)
    d1 = np.linalg.norm(l, axis=1)
    n_norm = np.linalg.norm(n, axis=1)
    bad = (d1 < 1e-6) | (n_norm < 1e-9 * np.maximum(d1, 1e-6) ** 2)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise PostureError(f"sample {i}: the arm triangle is degenerate (hand on the shoulder or arm straight)")
    m = np.cross(n, l)
    V = np.stack([l / d1[:, None], m / np.linalg.norm(m, axis=1)[:, None], n / n_norm[:, None]], axis=2)
    return V, d1, n_norm / d1


def cds(shoulder, elbow, hand, alpha1=ALPHA1, alpha2=ALPHA2):
    """CDS (N, 3, 3), its eigenvalues (N, 3) in major, median, minor order, and V."""
    V, d1, d2 = principal_axes(shoulder, elbow, hand)
    lam = np.stack([np.ones_like(d1), alpha1 / d1, alpha2 * d2], axis=1)
    C = np.einsum("nij,nj,nkj->nik", V, lam, V)
    return 0.5 * (C + np.transpose(C, (0, 2, 1))), lam, V


def endpoint_stiffness(shoulder, elbow, hand, a_cc, alpha1=ALPHA1, alpha2=ALPHA2):
    """K_c = A_cc CDS (eq. 2); A_cc (the CMS) scales the ellipsoid's volume [N/m]."""
    return a_cc * cds(shoulder, elbow, hand, alpha1, alpha2)[0]


def chol_vech(C):
    """Row-wise lower Cholesky entries (L11 L21 L22 L31 L32 L33) of SPD matrices (N, 3, 3) -> (N, 6)."""
    L = np.linalg.cholesky(C)
    return np.stack([L[:, 0, 0], L[:, 1, 0], L[:, 1, 1], L[:, 2, 0], L[:, 2, 1], L[:, 2, 2]], axis=1)


def vech_to_cds(y):
    """Inverse of chol_vech: (N, 6) -> L L^T (N, 3, 3)."""
    y = np.atleast_2d(y)
    L = np.zeros((len(y), 3, 3))
    L[:, 0, 0], L[:, 1, 0], L[:, 1, 1], L[:, 2, 0], L[:, 2, 1], L[:, 2, 2] = y.T
    return L @ np.transpose(L, (0, 2, 1))
