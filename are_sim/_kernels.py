"""The compiled (numba) inner loops of an episode.

* :func:`sox_step`, the homeokinesis ("Sox") step of ``docs/method/homeokinesis.md``, with its
  small dense linear algebra written out (LU with partial pivoting, Householder QR,
  the method's Gram-matrix pseudo-inverse for singular or non-finite cases);
* :func:`sense` and :func:`actuate`, the controller's view of ``data.sensordata`` and
  its writes to ``data.ctrl`` (the rules of :mod:`are_sim.controllers.mapping`);
* :func:`hk_control`, one whole control step under homeokinesis (sense, noise, step,
  noise, actuate) in one call, and :func:`record`, the trajectory and the instability
  checks after the physics.

They live in one module on purpose: numba's on-disk cache (``cache=True``) is checked
against the source file of each function only, so a kernel that called a kernel of
another file would keep a stale compiled copy of it when that file changed.

Every function is plain Python too: with ``NUMBA_DISABLE_JIT=1`` they run (slowly)
without compilation, which is how a failure in them is best debugged.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numba import njit

BUFFER_SIZE = 10

# The float parameters of sox_step (the vector ``fp``).
F_CREATIVITY = 0
F_EPS_A = 1
F_EPS_C = 2
F_CAUSEAWARE = 3
F_HARMONY = 4
F_EPS_S = 5  # eps_a factor_s with the extended model, else 0
F_DECAY_S = 6  # 10 damping with the extended model, else 0
F_W_B = 7  # eps_a factor_b
F_DECAY_B = 8  # damping
F_Q_H0 = 9  # harmony factor_h
F_Q_H1 = 10  # -2 sense factor_h
F_M2SENSE = 11  # -2 sense
F_DAMP_A = 12  # damping if A is learned, else 0
F_DAMP_C = 13  # damping if C is learned, else 0
F_CLIP_C = 14  # limit of each element of the C step (0.05 Sox, 0.1 ARE)
N_FLOAT = 15

# The integer parameters (``ip``).
I_S4AVG = 0
I_S4DELAY = 1
I_PSEUDO = 2
I_LOGARITHMIC = 3
I_LEARN_FIRST = 4  # 1: learn before acting, from the first call (ARE's port); 0: Sox
N_INT = 5


_uncached = False  # set once numba has found no folder to cache the kernels in


def _jit(function):
    """``function`` compiled by numba, cached on disk where numba finds a folder it may
    write (beside this file, the user's cache folder, or ``NUMBA_CACHE_DIR``); where it
    finds none (an install and a home the user cannot write), compiled in each process,
    with one warning that says how to keep the cache."""
    global _uncached
    if not _uncached:
        try:
            return njit(cache=True, nogil=True, error_model="numpy")(function)
        except RuntimeError as exc:  # numba's "cannot cache function ...: no locator"
            warnings.warn(f"{exc}; the simulator's kernels are compiled again in each "
                          "process (about 30 s before its first episode): set NUMBA_CACHE_DIR "
                          "to a folder you may write to keep them", RuntimeWarning,
                          stacklevel=2)
            _uncached = True
    return njit(nogil=True, error_model="numpy")(function)


# --------------------------------------------------------------------------- helpers


@_jit
def _clip(value, limit):
    """``value`` clipped to [-limit, limit]; NaN stays NaN (as numpy's clip)."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@_jit
def _copy(src, dst):
    """``dst[...] = src`` for vectors (a loop: slice assignment costs seconds to compile)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@_jit
def _copy2(src, dst):
    """``dst[...] = src`` for matrices."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@_jit
def _all_finite(a):
    """Whether every element of the matrix ``a`` is finite."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not math.isfinite(a[i, j]):
                return False
    return True


@_jit
def _lu_factor(a, piv):
    """LU factorisation with partial pivoting, in place (LAPACK's dgetf2).

    Row ``k`` was swapped with row ``piv[k]``. Returns False, leaving ``a`` part-way,
    when a pivot is exactly zero (the matrix is singular).
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        amax = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > amax:
                amax = abs(a[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        pivot = a[k, k]
        if pivot == 0.0:
            return False
        for i in range(k + 1, n):
            lik = a[i, k] / pivot
            a[i, k] = lik
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
    return True


@_jit
def _lu_solve(a, piv, b):
    """Solve ``M x = b`` in place, ``a, piv`` the LU factors of ``M``."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= a[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= a[i, j] * b[j]
        b[i] = acc / a[i, i]


@_jit
def _lu_solve_transposed(a, piv, b):
    """Solve ``M^T x = b`` in place, ``a, piv`` the LU factors of ``M``."""
    n = a.shape[0]
    for i in range(n):  # U^T w = b
        acc = b[i]
        for j in range(i):
            acc -= a[j, i] * b[j]
        b[i] = acc / a[i, i]
    for i in range(n - 1, -1, -1):  # L^T z = w
        acc = b[i]
        for j in range(i + 1, n):
            acc -= a[j, i] * b[j]
        b[i] = acc
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp


@_jit
def _matmul(a, b):
    """``a @ b`` for small matrices of any layout."""
    rows, inner = a.shape
    cols = b.shape[1]
    out = np.zeros((rows, cols))
    for i in range(rows):
        for k in range(inner):
            aik = a[i, k]
            for j in range(cols):
                out[i, j] += aik * b[k, j]
    return out


@_jit
def _matvec(a, x, out):
    """``out = a @ x``."""
    for i in range(a.shape[0]):
        acc = 0.0
        for j in range(a.shape[1]):
            acc += a[i, j] * x[j]
        out[i] = acc


@_jit
def _lu_inverse(r, out):
    """Plain (LU) inverse of ``r`` into ``out``; False when ``r`` is singular."""
    n = r.shape[0]
    a = r.copy()
    piv = np.empty(n, dtype=np.int64)
    if not _lu_factor(a, piv):
        return False
    col = np.empty(n)
    for j in range(n):
        for i in range(n):
            col[i] = 0.0
        col[j] = 1.0
        _lu_solve(a, piv, col)
        for i in range(n):
            out[i, j] = col[i]
    return True


@_jit
def inverse(r):
    """The method's inverse: ``r^-1``; only if that is not finite, ``(r + 1e-8 I)^-1``.

    If even the regularised matrix is singular (a state that is already not finite)
    the result is all NaN, so that the failure shows.
    """
    n = r.shape[0]
    out = np.empty((n, n))
    if _lu_inverse(r, out) and _all_finite(out):
        return out
    reg = r.copy()
    for i in range(n):
        reg[i, i] += 1e-8
    if not _lu_inverse(reg, out):
        for i in range(n):
            for j in range(n):
                out[i, j] = np.nan
    return out


@_jit
def pinv(m):
    """The method's pseudo-inverse: ``(M^T M)^-1 M^T`` for tall ``M``, else ``M^T (M M^T)^-1``."""
    rows, cols = m.shape
    if rows > cols:
        return _matmul(inverse(_matmul(m.T, m)), m.T)
    return _matmul(m.T, inverse(_matmul(m, m.T)))


@_jit
def _householder_qr(q, hv, beta):
    """Householder QR of the tall (or square) ``q`` in place: R in its upper triangle.

    The reflection ``k`` is ``I - beta[k] u u^T`` with ``u = hv[k:, k]``. Returns False
    when a diagonal element of R is exactly zero (``q`` is rank deficient), as LAPACK's
    least-squares driver dgels reports.
    """
    rows, cols = q.shape
    for k in range(cols):
        norm2 = 0.0
        for i in range(k, rows):
            norm2 += q[i, k] * q[i, k]
        norm = math.sqrt(norm2)
        if norm == 0.0:
            return False
        alpha = -norm if q[k, k] >= 0.0 else norm
        hv[k, k] = q[k, k] - alpha
        unorm2 = hv[k, k] * hv[k, k]
        for i in range(k + 1, rows):
            hv[i, k] = q[i, k]
            unorm2 += q[i, k] * q[i, k]
        bk = 2.0 / unorm2 if unorm2 > 0.0 else 0.0
        beta[k] = bk
        q[k, k] = alpha
        for i in range(k + 1, rows):
            q[i, k] = 0.0
        for j in range(k + 1, cols):
            s = 0.0
            for i in range(k, rows):
                s += hv[i, k] * q[i, j]
            s *= bk
            for i in range(k, rows):
                q[i, j] -= s * hv[i, k]
    return True


@_jit
def _reflect(hv, beta, k, vec):
    """Apply the Householder reflection ``k`` of :func:`_householder_qr` to ``vec``."""
    s = 0.0
    for i in range(k, hv.shape[0]):
        s += hv[i, k] * vec[i]
    s *= beta[k]
    for i in range(k, hv.shape[0]):
        vec[i] -= s * hv[i, k]


@_jit
def _solve_eta(a, xi, eta, lu, piv, q, hv, beta, rhs):
    """``eta = pinv(A) xi`` into ``eta`` (length m), pinv as the method defines it.

    Square invertible A: an LU solve (``pinv(A) = A^-1``). Otherwise, for an A of full
    rank, ``pinv(A) xi`` is the least-squares (tall A) or minimum-norm (wide A) solution
    of ``A eta = xi``, here by Householder QR. Only where that fails (rank deficiency) or
    is not finite does the method's Gram-matrix rule, with its regularisation, decide.
    """
    n, m = a.shape
    ok = True
    if n == m:
        _copy2(a, lu)
        ok = _lu_factor(lu, piv)
        if ok:
            _copy(xi, eta)
            _lu_solve(lu, piv, eta)
    elif n > m:  # least squares: A = QR, R eta = (Q^T xi)[:m]
        _copy2(a, q)
        ok = _householder_qr(q, hv, beta)
        if ok:
            _copy(xi, rhs)
            for k in range(m):
                _reflect(hv, beta, k, rhs)
            for i in range(m - 1, -1, -1):
                acc = rhs[i]
                for j in range(i + 1, m):
                    acc -= q[i, j] * eta[j]
                eta[i] = acc / q[i, i]
    else:  # minimum norm: A^T = QR, R^T z = xi, eta = Q [z; 0]
        _copy2(a.T, q)
        ok = _householder_qr(q, hv, beta)
        if ok:
            for i in range(n):
                acc = xi[i]
                for j in range(i):
                    acc -= q[j, i] * rhs[j]
                rhs[i] = acc / q[i, i]
            for i in range(n, m):
                rhs[i] = 0.0
            for k in range(n - 1, -1, -1):
                _reflect(hv, beta, k, rhs)
            _copy(rhs, eta)
    if ok:
        ee = 0.0
        for k in range(m):
            ee += eta[k] * eta[k]
        if math.isfinite(ee):
            return
    _matvec(pinv(a), xi, eta)


@_jit
def _v_chi_general(L, xi, a, c, pseudo, v, chi):
    """``v = Li xi`` and ``chi = Li^T v`` with the method's ``Li``; returns ``v^T v``.

    Used for the motor-space variants (pseudo 1-3) and, for pseudo 0, when L is
    singular or ``L^-1 xi`` not finite.
    """
    if pseudo == 0:
        li = pinv(L)
    elif pseudo == 1:
        li = _matmul(_matmul(c.T, inverse(_matmul(_matmul(a.T, L), c.T))), a.T)
    elif pseudo == 2:
        li = _matmul(_matmul(a, inverse(_matmul(_matmul(a.T, L), a))), a.T)
    else:
        li = _matmul(_matmul(a, inverse(_matmul(_matmul(c, L), a))), c)
    _matvec(li, xi, v)
    _matvec(li.T, v, chi)
    vv = 0.0
    for i in range(v.shape[0]):
        vv += v[i] * v[i]
    return vv


# ------------------------------------------------------------------ the Sox step


@_jit
def sox_step(x, y, A, S, C, b, h, xbuf, ybuf, v_avg, L, ist, fp, ip, wk, lu, piv, q, hv):
    """One call of the homeokinesis controller: ``y = step(x)``.

    The steps are those of docs/method/homeokinesis.md, "One call"; with
    ``ip[I_LEARN_FIRST]`` the learning step comes first, on every call (ARE's port: its
    prediction error is then ``x_{t-10} - (A y_{t-9} + S x_{t-9} + b)``).

    Args:
        x: the n sensor values.
        y: receives the m motor values.
        A, S, C, b, h: the model and controller parameters, updated in place.
        xbuf, ybuf: the ring buffers of smoothed sensors (10 x n) and motors (10 x m).
        v_avg: the running average of ``v``; L: receives the loop Jacobian.
        ist: ``[t]``, the number of calls since the reset.
        fp, ip: the float and integer parameters (``F_*``, ``I_*`` of this module).
        wk: work vector of at least ``4 n + 9 m + max(n, m)`` elements.
        lu: n x n work matrix; piv: n integers; q, hv: ``max(n, m) x min(n, m)`` work.
    """
    n = x.shape[0]
    m = y.shape[0]
    t = ist[0]
    slot = t % BUFFER_SIZE
    if ip[I_LEARN_FIRST]:  # ARE: learn now, the newest slot still holding x, y of t - 10
        _learn(slot, A, S, C, b, h, xbuf, ybuf, v_avg, L, fp, ip, wk, lu, piv, q, hv)
    xs = xbuf[slot]
    s4avg = ip[I_S4AVG]
    if s4avg > 1:  # x_smooth += (x - x_smooth) / s4avg, into this slot
        prev = xbuf[(slot + BUFFER_SIZE - 1) % BUFFER_SIZE]
        for j in range(n):
            xs[j] = (x[j] - prev[j]) / s4avg + prev[j]
    else:
        for j in range(n):
            xs[j] = x[j]
    creativity = fp[F_CREATIVITY]
    for k in range(m):
        acc = h[k]
        if creativity != 0.0:
            for j in range(n):
                acc += C[k, j] * (v_avg[j] * creativity + xs[j])
        else:
            for j in range(n):
                acc += C[k, j] * xs[j]
        y[k] = math.tanh(acc)
        ybuf[slot, k] = y[k]
    t += 1
    ist[0] = t
    if t > BUFFER_SIZE and not ip[I_LEARN_FIRST]:
        _learn(slot, A, S, C, b, h, xbuf, ybuf, v_avg, L, fp, ip, wk, lu, piv, q, hv)


@_jit
def _learn(c, A, S, C, b, h, xbuf, ybuf, v_avg, L, fp, ip, wk, lu, piv, q, hv):
    """One learning step with the newest buffer slot ``c``.

    This is step 4 of docs/method/homeokinesis.md, "One call".

    Every quantity is computed with the parameters as they were before the update; the
    updates themselves are element-wise, so each is applied where it is computed.
    """
    n, m = A.shape
    d = (c - ip[I_S4DELAY] + BUFFER_SIZE) % BUFFER_SIZE
    xf = xbuf[c]
    x = xbuf[d]  # the delayed (smoothed) sensors
    ye = ybuf[d]  # the motors emitted then
    xi = wk[0:n]
    v = wk[n : 2 * n]
    chi = wk[2 * n : 3 * n]
    vh = wk[3 * n : 4 * n]
    o = 4 * n
    yh = wk[o : o + m]
    g = wk[o + m : o + 2 * m]
    mu = wk[o + 2 * m : o + 3 * m]
    ey = wk[o + 3 * m : o + 4 * m]
    wy = wk[o + 4 * m : o + 5 * m]
    eta = wk[o + 5 * m : o + 6 * m]
    g0 = wk[o + 6 * m : o + 7 * m]
    g1 = wk[o + 7 * m : o + 8 * m]
    beta = wk[o + 8 * m : o + 9 * m]
    o += 9 * m
    rhs = wk[o : o + max(n, m)]

    # Prediction error xi = x_f - (A y_e + b + S x).
    for i in range(n):
        acc = b[i]
        for j in range(n):
            acc += S[i, j] * x[j]
        for k in range(m):
            acc += A[i, k] * ye[k]
        xi[i] = xf[i] - acc
    # y_h = tanh(C x + h), g = 1 - y_h^2.
    for k in range(m):
        acc = h[k]
        for j in range(n):
            acc += C[k, j] * x[j]
        yk = math.tanh(acc)
        yh[k] = yk
        g[k] = 1.0 - yk * yk
    # L = A diag(g) C + S.
    for i in range(n):
        for j in range(n):
            acc = S[i, j]
            for k in range(m):
                acc += A[i, k] * (C[k, j] * g[k])
            L[i, j] = acc

    # v = L^+ xi and chi = L^+T v (pinv(L) = L^-1 for an invertible square L).
    pseudo = ip[I_PSEUDO]
    vv = math.nan
    if pseudo == 0:
        _copy2(L, lu)
        if _lu_factor(lu, piv):
            _copy(xi, v)
            _lu_solve(lu, piv, v)
            vv = 0.0
            for i in range(n):
                vv += v[i] * v[i]
            if math.isfinite(vv):
                _copy(v, chi)
                _lu_solve_transposed(lu, piv, chi)
    if not math.isfinite(vv):  # a motor-space variant, or the method's rule for a bad L
        vv = _v_chi_general(L, xi, A, C, pseudo, v, chi)

    # mu = g (.) A^T chi; ey = mu (.) (C v) (.) y_h (epsrel (.) y_h without 2 sense).
    for k in range(m):
        acc = 0.0
        for i in range(n):
            acc += chi[i] * A[i, k]
        mu[k] = acc * g[k]
        acc = 0.0
        for j in range(n):
            acc += v[j] * C[k, j]
        ey[k] = mu[k] * acc * yh[k]

    # v_avg += 0.1 (v - v_avg)
    for j in range(n):
        v_avg[j] += (v[j] - v_avg[j]) * 0.1

    # Model step: b, S, A += clip_0.1(...), then the damping of A.
    eps_a = fp[F_EPS_A]
    if eps_a > 0.0:
        causeaware = fp[F_CAUSEAWARE]
        if causeaware != 0.0:  # y_hat = y_h + causeaware eta
            _solve_eta(A, xi, eta, lu, piv, q, hv, beta, rhs)
            for k in range(m):
                wy[k] = (eta[k] * causeaware + yh[k]) * eps_a
        else:
            for k in range(m):
                wy[k] = yh[k] * eps_a
        w_b = fp[F_W_B]
        decay_b = fp[F_DECAY_B]
        for i in range(n):
            b[i] += _clip(xi[i] * w_b - b[i] * decay_b, 0.1)
        eps_s = fp[F_EPS_S]
        decay_s = fp[F_DECAY_S]
        if eps_s != 0.0 or decay_s != 0.0:
            for i in range(n):
                for j in range(n):
                    S[i, j] += _clip(xi[i] * (x[j] * eps_s) - S[i, j] * decay_s, 0.1)
        damp_a = fp[F_DAMP_A]
        for i in range(n):
            for k in range(m):
                a = A[i, k] + _clip(xi[i] * wy[k], 0.1)
                if damp_a != 0.0:  # A += clip_0.1(damping (A_native - A)^3)
                    e = (1.0 if i == k else 0.0) - a
                    a += _clip(e * e * e * damp_a, 0.1)
                A[i, k] = a

    # Controller step: C, h += clip_0.05(...), then the damping of C.
    eps_c = fp[F_EPS_C]
    if eps_c > 0.0:
        scale = eps_c * 0.1 / (vv + 0.001) if ip[I_LOGARITHMIC] else eps_c
        for k in range(m):
            g0[k] = mu[k] * scale
            g1[k] = ey[k] * scale
        harmony = fp[F_HARMONY]
        for j in range(n):  # v_hat = v + harmony x
            vh[j] = v[j] + x[j] * harmony if harmony != 0.0 else v[j]
        m2sense = fp[F_M2SENSE]
        q_h0 = fp[F_Q_H0]
        q_h1 = fp[F_Q_H1]
        damp_c = fp[F_DAMP_C]
        clip_c = fp[F_CLIP_C]
        for k in range(m):
            h[k] += _clip(q_h0 * g0[k] + q_h1 * g1[k], 0.05)
            for j in range(n):
                cc = C[k, j] + _clip(vh[j] * g0[k] + (x[j] * m2sense) * g1[k], clip_c)
                if damp_c != 0.0:  # C += clip_0.05(damping (C_native - C)^3)
                    e = (1.2 if j == k else 0.0) - cc
                    cc += _clip(e * e * e * damp_c, 0.05)
                C[k, j] = cc


# --------------------------------------------------------------- episode glue


# Input channel kinds of sense() (are_sim.profiles.IN_*).
_IN_SCALED, _IN_ANGLE, _IN_NEARNESS, _IN_DISTANCE, _IN_IR = 0, 1, 2, 3, 4


@_jit
def sense(sensordata, kind, adr, scale, ir, noise, x):
    """The controller inputs, with their noise, into ``x``: one per channel.

    Channel ``c`` reads ``sensordata[adr[c]]`` as its ``kind[c]`` says: scaled (divided by
    ``scale[c]``, clipped to [-1, 1]), an angle (wrapped to [-pi, pi)), a rangefinder's
    nearness ``1 - clip(d / scale[c], 0, 1)`` or its distance ``d`` (both 0 when nothing
    is within ``scale[c]``), or the IR bit ``ir[adr[c]]``; ``noise[c]`` is added.
    """
    for c in range(kind.shape[0]):
        k = kind[c]
        if k == _IN_IR:
            value = ir[adr[c]]
        else:
            v = sensordata[adr[c]]
            if k == _IN_SCALED:
                value = _clip(v / scale[c], 1.0)
            elif k == _IN_ANGLE:
                value = v - 2.0 * math.pi * math.floor((v + math.pi) / (2.0 * math.pi))
            elif v < 0.0 or v > scale[c]:  # nothing within range
                value = 0.0
            elif k == _IN_NEARNESS:
                value = 1.0 - v / scale[c]
            else:
                value = v
        x[c] = value + noise[c]


@_jit
def sense_new(sensordata, kind, adr, scale, ir, noise):
    """:func:`sense` into a new array."""
    x = np.empty(noise.shape[0])
    sense(sensordata, kind, adr, scale, ir, noise, x)
    return x


@_jit
def actuate(y, noise, scale, osc_index, osc_q, gain, amplitude, t, act_idx, ctrl):
    """Write the actuator targets of the outputs ``y`` plus ``noise`` into ``ctrl``.

    Each output is clipped to [-1, 1]; a motor with ``osc_index[k] < 0`` gets
    ``scale[k]`` times it (a wheel velocity, a joint position), one with
    ``osc_index[k] = j`` drives oscillator ``j`` (``JointOscillator``: the output is a
    frequency ``f = 1.5 (u + 1)``, the target ``q_j += gain f cos(f t)``, clipped to
    +-amplitude) and gets its target.
    """
    for k in range(y.shape[0]):
        u = _clip(y[k] + noise[k], 1.0)
        j = osc_index[k]
        if j < 0:
            cmd = u * scale[k]
        else:
            f = (u + 1.0) * 1.5
            cmd = _clip(osc_q[j] + math.cos(f * t) * f * gain, amplitude)
            osc_q[j] = cmd
        ctrl[act_idx[k]] = cmd


@_jit
def hk_control(step, noise, sensordata, kind, adr, in_scale, ir,
               scale, osc_index, osc_q, gain, amplitude, t, act_idx, ctrl, x, y,
               A, S, C, b, h, xbuf, ybuf, v_avg, L, ist, fp, ip, wk, lu, piv, q, hv):
    """One control step under homeokinesis: :func:`sense`, :func:`sox_step`, :func:`actuate`.

    ``noise[step]`` holds the step's input noise, then its output noise.
    """
    n = x.shape[0]
    row = noise[step]
    sense(sensordata, kind, adr, in_scale, ir, row[:n], x)
    sox_step(x, y, A, S, C, b, h, xbuf, ybuf, v_avg, L, ist, fp, ip, wk, lu, piv, q, hv)
    actuate(y, row[n:], scale, osc_index, osc_q, gain, amplitude, t, act_idx, ctrl)


@_jit
def record(done, xpos, bodies, traj, warnings, unstable, start_z, fly_height):
    """Store the positions of ``bodies`` (the base first) as ``traj[:, done]``.

    Returns True when the step went wrong: one of the ``unstable`` MuJoCo warnings has
    been raised, the base position is not finite, or the base flew higher than
    ``fly_height`` above ``start_z``.
    """
    for k in range(bodies.shape[0]):
        for c in range(3):
            traj[k, done, c] = xpos[bodies[k], c]
    bad = False
    for w in unstable:
        if warnings[w] != 0:
            bad = True
    base = bodies[0]
    for c in range(3):
        if not math.isfinite(xpos[base, c]):
            bad = True
    if xpos[base, 2] - start_z > fly_height:
        bad = True
    return bad
