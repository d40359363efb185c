"""Standard errors of least-squares fits, shared by every fit in pykolm
(the non-local fits here, pykolm.analysis.rheology's local law, pykolm.analysis.propagator's
Eq. (6))."""
import numpy as np


def standard_errors(J, chi2, dof, weighted):
    """sqrt(diag((J^T J)^-1)) for the Jacobian J of the weighted residuals at
    the optimum. With data errors (weighted) that is the covariance; without,
    it is scaled by the reduced chi2, the scatter's estimate of the errors,
    and NaN when no scatter is left (dof = 0: an interpolation). inf for a
    parameter the data do not determine (singular J^T J, negative variance)."""
    J = np.asarray(J, dtype=float)
    scale = 1.0 if weighted else (chi2 / dof if dof > 0 else float("nan"))
    try:
        var = np.diag(np.linalg.inv(J.T @ J)) * scale
    except np.linalg.LinAlgError:
        return [float("inf")] * J.shape[1]
    return [float("nan") if np.isnan(v) else float(np.sqrt(v)) if v >= 0 else float("inf")
            for v in var]
