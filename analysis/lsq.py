"""The one weighted linear least-squares routine of the analysis (pure numpy).

``y = X c`` with absolute one-sigma errors ``s`` of ``y``: minimise
``chi2 = sum_k ((y_k - (X c)_k) / s_k)^2``. The covariance of ``c`` is
``(X^T W X)^-1``, ``W = diag(1/s^2)``, not rescaled by ``chi2/dof`` (the
errors are the batch-means errors of the runs). Used by the fits to
``gammadot -> 0`` (the linear part at fixed exponent, ``analysis.fits``),
the local exponents and crossings of ``phi_J`` (``analysis.jamming``) and
the lines, slopes and two-line breaks of the comparison
(``analysis.compare``).
"""
import numpy as np


def weighted_least_squares(X, y, s):
    """Weighted least squares ``y = X c``: ``(c, cov, chi2)``.

    ``X`` is the ``(n, m)`` design matrix, ``y`` and ``s`` (> 0) have length
    ``n``. ``cov`` is the pseudo-inverse of ``X^T W X`` (a rank-deficient
    design gives finite numbers there, not an error: check the rank where
    it matters)."""
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    Xw, yw = X / s[:, None], y / s
    coef, *_ = np.linalg.lstsq(Xw, yw, rcond=None)
    cov = np.linalg.pinv(Xw.T @ Xw)
    resid = yw - Xw @ coef
    return coef, cov, float(resid @ resid)


def weighted_polyfit(x, y, s, degree):
    """Weighted polynomial ``y = sum_k c_k x^k`` (increasing powers):
    ``(c, cov, chi2)`` as :func:`weighted_least_squares`."""
    X = np.vander(np.asarray(x, dtype=np.float64), degree + 1, increasing=True)
    return weighted_least_squares(X, y, s)
