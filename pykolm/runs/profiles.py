"""Binned profiles along y from the C sampler's sums, block statistics,
Fourier coefficients, the slab momentum balance and the steady-state check.

Conventions (DESIGN.md section 2): sigma_xy = -(1/area) sum f_x y_ij,
sigma_yy = +(1/area) sum f_y y_ij; slab momentum balance in steady state:
d sigma_xy / dy = eta n(y) (v_x(y) - u(y)) with eta = 1.
"""
import numpy as np

from .._core import BIN_COLUMNS

COL = {name: k for k, name in enumerate(BIN_COLUMNS)}
HARMONICS = 3


def bin_centres(L, n_bins):
    h = L / n_bins
    return (np.arange(n_bins) + 0.5) * h


def derivative(f, L, method="spectral"):
    """d f / dy of a periodic profile on bin centres: 'spectral' (FFT) or
    'central' (second-order finite differences)."""
    f = np.asarray(f, dtype=float)
    n = f.shape[-1]
    if method == "spectral":
        k = 2 * np.pi * np.fft.rfftfreq(n, d=L / n)
        fk = np.fft.rfft(f) * 1j * k
        if n % 2 == 0:
            fk[-1] = 0.0  # the Nyquist mode has no well-defined derivative
        return np.fft.irfft(fk, n)
    if method == "central":
        return (np.roll(f, -1) - np.roll(f, 1)) / (2 * L / n)
    raise ValueError(f"method={method!r} is invalid: expected 'spectral' or 'central'")


def profiles_from_sums(bins, n_samples, L, *, method="spectral", shear_rate=0.0):
    """Profiles of one block from the sampler's bin sums (n_bins, 8) over
    n_samples samples. Bins without disks give NaN velocities. shear_rate:
    the imposed rate of a simple shear (Lees-Edwards), whose v_x jumps by
    shear_rate L across y = 0 / L: the derivative is taken of the periodic
    v_x - shear_rate y, and shear_rate added back."""
    n_bins = bins.shape[0]
    h = L / n_bins
    slab = L * h * n_samples
    count = bins[:, COL["count"]]
    with np.errstate(invalid="ignore", divide="ignore"):
        v_x = bins[:, COL["vx"]] / count
        u = (bins[:, COL["vx"]] - bins[:, COL["fx"]]) / count
    out = dict(
        v_x=v_x,
        u=u,
        sigma_xy=bins[:, COL["sxy"]] / slab,
        sigma_yy=bins[:, COL["syy"]] / slab,
        sigma_xx=bins[:, COL["sxx"]] / slab,
        phi=bins[:, COL["area"]] / slab,
        number_density=count / slab,
        # the contact force density, = eta n (v_x - u) = d sigma_xy / dy in
        # steady state: it balances the reservoir drag, -eta n (v_x - u)
        drag=bins[:, COL["fx"]] / slab,
        # method of planes at the lower bin edges y = k h
        sigma_xy_mop=bins[:, COL["mop"]] / (L * n_samples),
    )
    y = bin_centres(L, n_bins)
    out["shear_rate"] = derivative(v_x - shear_rate * y, L, method) + shear_rate
    return out


def block_statistics(blocks):
    """Mean and standard error (std / sqrt(n_blocks)) over block profiles."""
    names = blocks[0].keys()
    stacked = {k: np.array([b[k] for b in blocks]) for k in names}
    n = len(blocks)
    mean = {k: v.mean(axis=0) for k, v in stacked.items()}
    err = {k: (v.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(v.shape[1:], np.nan))
           for k, v in stacked.items()}
    return mean, err


def fourier_coefficients(f, L, mode, harmonics=HARMONICS, y=None):
    """c_m = (2/n) sum_b f(y_b) exp(-i m q_n y_b) for m = 1..harmonics, so that
    f = Re(c_m) cos + (-Im(c_m)) sin: a profile A sin(q_n y) gives c_1 = -i A.
    n points per box resolve m n_mode < n / 2 only: higher harmonics would alias
    onto lower ones (at 4 bins per wavelength a pure sine has |c_3| = |c_1|), so
    they are NaN. f may carry leading axes (profiles of several blocks)."""
    f = np.asarray(f, dtype=float)
    n = f.shape[-1]
    y = bin_centres(L, n) if y is None else y
    q = 2 * np.pi * mode / L
    m = np.arange(1, harmonics + 1)[:, None]
    c = (2.0 / n) * np.sum(f[..., None, :] * np.exp(-1j * m * q * y), axis=-1)
    c[..., (m[:, 0] * mode >= n / 2)] = np.nan
    return c


def momentum_residual(profiles, L, mode):
    """Residuals of the slab momentum balance d sigma_xy/dy = eta n (v_x - u).

    Returns (ik, mop):
    ik: at the imposed wave number, |i q_n s - d| / |d| with s, d the q_n
        Fourier coefficients of the Irving-Kirkwood sigma_xy and of the drag
        density eta n (v_x - u). The mode carries the signal; bin-to-bin
        derivatives of a noisy profile would measure the noise instead.
    mop: rms over bins of (sigma_mop(top) - sigma_mop(bottom))/h - drag,
        relative to the rms drag: an exact identity for every configuration,
        so it is zero to rounding for any run.
    """
    q = 2 * np.pi * mode / L
    h = L / len(profiles["drag"])
    s = fourier_coefficients(profiles["sigma_xy"], L, mode)[0]
    d = fourier_coefficients(profiles["drag"], L, mode)[0]
    ik = float(abs(1j * q * s - d) / abs(d)) if abs(d) > 0 else float("nan")
    mop = (np.roll(profiles["sigma_xy_mop"], -1) - profiles["sigma_xy_mop"]) / h - profiles["drag"]
    scale = np.sqrt(np.mean(profiles["drag"] ** 2))
    return ik, float(np.sqrt(np.mean(mop ** 2)) / scale) if scale > 0 else 0.0


# a trend over fewer blocks has no error
MIN_TREND_BLOCKS = 4


def too_few_blocks(n):
    """The undetermined verdict of a steady-state check over n <
    MIN_TREND_BLOCKS blocks, or None for enough blocks."""
    if n < MIN_TREND_BLOCKS:
        return dict(steady=False, details=f"undetermined: {n} blocks give no error of a trend "
                                          f"(n_blocks >= {MIN_TREND_BLOCKS} do)")
    return None


def trend_test(label, values, n_sigma=3.0, tolerance=0.02):
    """Whether `values` (one per block of the window, in order, finite, at
    least MIN_TREND_BLOCKS) hold steady: a straight line through them gives
    the change over the window and its standard error; consistent when the
    change is not significant (Student's t with n - 2 degrees of freedom, at
    the two-sided level of n_sigma normal standard deviations: errors from a
    few blocks need the t quantile, or steady runs are called drifting), or
    is below `tolerance` of the mean (a drift too small to matter however
    precise the data). Returns (consistent, a line of the verdict's details
    that starts with `label`)."""
    from scipy import stats
    values = np.asarray(values, dtype=float)
    n = len(values)
    threshold = stats.t.isf(stats.norm.sf(n_sigma), n - 2)
    k = np.arange(n) - (n - 1) / 2
    mean = values.mean()
    slope = np.sum(k * (values - mean)) / np.sum(k * k)
    rest = values - mean - slope * k
    slope_err = np.sqrt(np.sum(rest ** 2) / (n - 2) / np.sum(k * k))
    change, change_err = slope * (n - 1), slope_err * (n - 1)
    ok = bool(abs(change) <= threshold * change_err or abs(change) <= tolerance * abs(mean))
    return ok, (f"{label}: {mean:.4g}, change over the window {change:+.2g} +- {change_err:.2g}"
                f" -> {'consistent' if ok else 'DRIFTING'}")


def steady_state_check(blocks, L, mode, n_sigma=3.0, tolerance=0.02):
    """Look for a trend over the window's blocks in the q_n Fourier
    amplitudes of sigma_xy and v_x and in the 2 q_n amplitude of phi
    (migration: phi follows |shear rate|, of period half the flow's, and is
    the slowest to settle), each by trend_test. phi's 2 q_n is left out
    where the bins cannot resolve it; fewer than MIN_TREND_BLOCKS blocks
    leave the verdict undetermined (too_few_blocks)."""
    n = len(blocks)
    undetermined = too_few_blocks(n)
    if undetermined:
        return undetermined
    verdicts, details = [], []
    for name, m in (("sigma_xy", 1), ("v_x", 1), ("phi", 2)):
        label = f"|{name}(q_n)|" if m == 1 else f"|{name}({m} q_n)|"
        amps = np.abs(fourier_coefficients([b[name] for b in blocks], L, mode)[:, m - 1])
        if name == "phi" and np.all(np.isnan(amps)) and 2 * mode >= len(blocks[0][name]) / 2:
            details.append(f"{label}: not resolved by the bins")
            continue
        if not np.all(np.isfinite(amps)):
            # a bin without disks in some block has no mean v_x: no amplitude
            verdicts.append(False)
            details.append(f"{label}: undetermined (a bin held no disk in some block)")
            continue
        ok, line = trend_test(label, amps, n_sigma, tolerance)
        verdicts.append(ok)
        details.append(line)
    tested = (f"Each amplitude is tested for a drift by a straight line through its {n} block values; "
              f"steady means that no change over the window exceeds both {n_sigma:g} sigma "
              f"(Student's t) and {tolerance:.0%} of the amplitude, and an undetermined amplitude "
              f"(no value in some block) counts as not steady. ")
    return dict(steady=all(verdicts), details=tested + "; ".join(details))
