"""The time loops of the numba kernels, as source text appended to each model's generated ``f_model``/``g_model``.

``toolkit.estimation.accel.jit`` writes one module per model: the two traced model functions followed by this text,
so numba compiles (and caches on disk) the loops with the model inlined. The loops are the numpy reference code of
``toolkit.estimation.simulate`` (RK4, Jategaonkar, *Flight Vehicle System Identification*, 2nd ed., AIAA 2015,
Sec. 3.3, with the mid-step inputs ``u12`` (N − 1, nu) computed by ``toolkit.estimation.input_rule``, the numpy
path's array; the constant-gain filter, Eqs. 5.45-5.47) and of
``toolkit.estimation.fem_ekf.ekf_pass`` (the extended Kalman filter, Jazwinski 1970, Sec. 8.3), operation for
operation in the same order; matrix products sum over the inner index in increasing order. The EKF's symmetric
results (B_k, the Joseph-form P̂_k, P_{k+1}) are summed on the upper triangle and mirrored where numpy computes the
full product and symmetrises (the same to rounding, 6e-15 relative on lon_gust), and its Qd sums skip the states
without process noise (exact zeros). Kept as text (not compiled here) because numba's on-disk cache needs the
functions in a real source file.
"""

_JACOBIAN = '''

@_njit
def _jac_{m}(t, x, u, p, dx, xp, vp, vm, J):
    """J = d{m}/dx by central differences with the step dx (fem_ekf: its _stack, then the differences)."""
    nx = x.shape[0]
    for i in range(nx):
        for q in range(nx):
            xp[q] = x[q]
        xp[i] = x[i] + dx
        {m}_model(t, xp, u, p, vp)
        xp[i] = x[i] - dx
        {m}_model(t, xp, u, p, vm)
        for a in range(J.shape[0]):
            J[a, i] = (vp[a] - vm[a]) / (2 * dx)
'''

LOOPS = _JACOBIAN.format(m="f") + _JACOBIAN.format(m="g") + '''

@_njit
def _rk4(t, x, u1, u12, u2, p, dt, k1, k2, k3, k4, xs, out):
    f_model(t, x, u1, p, k1)
    _rk4_from(t, x, u12, u2, p, dt, k1, k2, k3, k4, xs, out)


@_njit
def _rk4_from(t, x, u12, u2, p, dt, k1, k2, k3, k4, xs, out):
    """The RK4 step with its first stage k1 = f(t, x, u1) given (the EKF has it from f's Jacobian)."""
    nx = x.shape[0]
    h2 = 0.5 * dt
    for i in range(nx):
        xs[i] = x[i] + h2 * k1[i]
    f_model(t + h2, xs, u12, p, k2)
    for i in range(nx):
        xs[i] = x[i] + h2 * k2[i]
    f_model(t + h2, xs, u12, p, k3)
    for i in range(nx):
        xs[i] = x[i] + dt * k3[i]
    f_model(t + dt, xs, u2, p, k4)
    h6 = dt / 6.0
    for i in range(nx):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@_njit
def _rk4_work(nx, nu):
    """The stage vectors k1..k4, the stage state and the mid-interval input of ``_rk4``."""
    return np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nu)


@_njit
def filter_pass(time, u, u12, z, x0, theta, gain, use_gain, dt, Y):
    nb, n, ny = Y.shape
    nx = x0.shape[1]
    nu = u.shape[1]
    x = np.empty(nx)
    xh = np.empty(nx)
    e = np.empty(ny)
    y = np.empty(ny)
    k1, k2, k3, k4, xs, um = _rk4_work(nx, nu)
    for b in range(nb):
        p = theta[b]
        for i in range(nx):
            x[i] = x0[b, i]
        for k in range(n):
            g_model(time[k], x, u[k], p, y)
            for j in range(ny):
                Y[b, k, j] = y[j]
            if k == n - 1:
                break
            if use_gain:
                for j in range(ny):
                    e[j] = z[k, j] - y[j]
                for i in range(nx):
                    s = 0.0
                    for j in range(ny):
                        s += gain[b, i, j] * e[j]
                    xh[i] = x[i] + s
            else:
                for i in range(nx):
                    xh[i] = x[i]
            for j in range(nu):
                um[j] = u12[k, j]
            _rk4(time[k], xh, u[k], um, u[k + 1], p, dt, k1, k2, k3, k4, xs, x)


@_njit
def _rk4_lanes(t, x, u1, u12, u2, p, dt, k1, k2, k3, k4, xs, out):
    """``_rk4`` for the rows of x (lanes, nx) side by side (``f_lanes``), each row's operations in ``_rk4``'s order."""
    lanes, nx = x.shape
    h2 = 0.5 * dt
    f_lanes(t, x, u1, p, k1)
    for r in range(lanes):
        for i in range(nx):
            xs[r, i] = x[r, i] + h2 * k1[r, i]
    f_lanes(t + h2, xs, u12, p, k2)
    for r in range(lanes):
        for i in range(nx):
            xs[r, i] = x[r, i] + h2 * k2[r, i]
    f_lanes(t + h2, xs, u12, p, k3)
    for r in range(lanes):
        for i in range(nx):
            xs[r, i] = x[r, i] + dt * k3[r, i]
    f_lanes(t + dt, xs, u2, p, k4)
    h6 = dt / 6.0
    for r in range(lanes):
        for i in range(nx):
            out[r, i] = x[r, i] + h6 * (k1[r, i] + 2.0 * (k2[r, i] + k3[r, i]) + k4[r, i])


@_njit
def filter_pass_lanes(time, u, u12, z, x0, theta, gain, use_gain, dt, Y):
    """``filter_pass`` for a multiple of LANES rows, LANES of them side by side (``f_lanes``, ``g_lanes``): the
    same operations per row in the same order, so the same numbers."""
    nb, n, ny = Y.shape
    nx = x0.shape[1]
    nu = u.shape[1]
    L = LANES
    x = np.empty((L, nx))
    xh = np.empty((L, nx))
    e = np.empty(ny)
    y = np.empty((L, ny))
    k1 = np.empty((L, nx))
    k2 = np.empty((L, nx))
    k3 = np.empty((L, nx))
    k4 = np.empty((L, nx))
    xs = np.empty((L, nx))
    um = np.empty(nu)
    for b0 in range(0, nb, L):
        p = theta[b0:b0 + L]
        for r in range(L):
            for i in range(nx):
                x[r, i] = x0[b0 + r, i]
        for k in range(n):
            g_lanes(time[k], x, u[k], p, y)
            for r in range(L):
                for j in range(ny):
                    Y[b0 + r, k, j] = y[r, j]
            if k == n - 1:
                break
            if use_gain:
                for r in range(L):
                    for j in range(ny):
                        e[j] = z[k, j] - y[r, j]
                    for i in range(nx):
                        s = 0.0
                        for j in range(ny):
                            s += gain[b0 + r, i, j] * e[j]
                        xh[r, i] = x[r, i] + s
            else:
                for r in range(L):
                    for i in range(nx):
                        xh[r, i] = x[r, i]
            for j in range(nu):
                um[j] = u12[k, j]
            _rk4_lanes(time[k], xh, u[k], um, u[k + 1], p, dt, k1, k2, k3, k4, xs, x)


@_njit
def _matmul(a, b, out):
    n, m = a.shape
    q = b.shape[1]
    for i in range(n):
        for j in range(q):
            s = 0.0
            for k in range(m):
                s += a[i, k] * b[k, j]
            out[i, j] = s


@_njit
def _solve_t(Bk, PCt, K, lu, rhs):
    """K = PCt Bk^-1 (K (nx, ny)) by LU with partial pivoting of Bk (ny, ny); False when Bk is singular."""
    ny = Bk.shape[0]
    nx = PCt.shape[0]
    for i in range(ny):
        for j in range(ny):
            lu[i, j] = Bk[i, j]
    for i in range(ny):  # K Bk = PCt  <=>  Bk^T K^T = PCt^T; Bk is symmetric: solve Bk K^T = PCt^T
        for r in range(nx):
            rhs[i, r] = PCt[r, i]
    for c in range(ny):
        piv = c
        big = abs(lu[c, c])
        for r in range(c + 1, ny):
            if abs(lu[r, c]) > big:
                big = abs(lu[r, c])
                piv = r
        if big == 0.0 or not np.isfinite(big):
            return False
        if piv != c:
            for j in range(ny):
                tmp = lu[c, j]
                lu[c, j] = lu[piv, j]
                lu[piv, j] = tmp
            for r in range(nx):
                tmp = rhs[c, r]
                rhs[c, r] = rhs[piv, r]
                rhs[piv, r] = tmp
        for r in range(c + 1, ny):
            f = lu[r, c] / lu[c, c]
            for j in range(c + 1, ny):
                lu[r, j] -= f * lu[c, j]
            for q in range(nx):
                rhs[r, q] -= f * rhs[c, q]
    for c in range(ny - 1, -1, -1):
        for q in range(nx):
            s = rhs[c, q]
            for j in range(c + 1, ny):
                s -= lu[c, j] * K[q, j]
            K[q, c] = s / lu[c, c]
    return True


@_njit
def _taylor4(M, out, M2, t1):
    """I + M + M^2/2 + M^3/6 + M^4/24 as fem_ekf._taylor4: (M^2 (I/2 + M/6 + M^2/24) + I) + M (two products)."""
    n = M.shape[0]
    _matmul(M, M, M2)
    for i in range(n):
        for j in range(n):
            t1[i, j] = ((0.5 if i == j else 0.0) + M[i, j] / 6.0) + M2[i, j] / 24.0
    _matmul(M2, t1, out)
    for i in range(n):
        out[i, i] += 1.0
        for j in range(n):
            out[i, j] += M[i, j]


@_njit
def ekf(time, u, u12, z, x0, theta, FF, R, P0, bad, dx, dt, Y, E, Bs, Ksum):
    nb, n, ny = Y.shape
    nx = x0.shape[1]
    nu = u.shape[1]
    k1, k2, k3, k4, xs, um = _rk4_work(nx, nu)
    x = np.empty(nx)
    xh = np.empty(nx)
    y = np.empty(ny)
    e = np.empty(ny)
    C = np.empty((ny, nx))
    A = np.empty((nx, nx))
    P = np.empty((nx, nx))
    PCt = np.empty((nx, ny))
    Bk = np.empty((ny, ny))
    K = np.empty((nx, ny))
    KC = np.empty((nx, nx))
    IKC = np.empty((nx, nx))
    T1 = np.empty((nx, nx))
    T2 = np.empty((nx, nx))
    Ph = np.empty((nx, nx))
    KR = np.empty((nx, ny))
    half = np.empty((nx, nx))
    phi = np.empty((nx, nx))
    Ad = np.empty((nx, nx))
    mid = np.empty((nx, nx))
    endm = np.empty((nx, nx))
    qd = np.empty((nx, nx))
    lu = np.empty((ny, ny))
    rhs = np.empty((ny, nx))
    qi = np.empty(nx, np.int64)  # the states with process noise (Q = diag(FF): the others add nothing to Qd)
    for b in range(nb):
        p = theta[b]
        isbad = bad[b]
        nq = 0
        for q in range(nx):
            if FF[b, q] != 0.0:
                qi[nq] = q
                nq += 1
        for i in range(nx):
            x[i] = x0[b, i]
            for j in range(nx):
                P[i, j] = P0[b, i, j]
        for k in range(n):
            t = time[k]
            uk = u[k]
            gj_model(t, x, uk, p, dx, y, C)  # y = g and C = dg/dx (accel.derivative, or central differences)
            _matmul(P, C.T, PCt)
            for a in range(ny):  # B = C PCt + R, symmetric: the upper triangle, mirrored
                for c in range(a, ny):
                    s = 0.0
                    for q in range(nx):
                        s += C[a, q] * PCt[q, c]
                    Bk[a, c] = s
                    Bk[c, a] = s
                Bk[a, a] += R[b, a]
            for a in range(ny):
                e[a] = z[k, a] - y[a]
                Y[b, k, a] = y[a]
                E[b, k, a] = e[a]
                for c in range(ny):
                    Bs[b, k, a, c] = Bk[a, c]
            if k == n - 1:
                break
            fin = True
            for a in range(ny):
                for c in range(ny):
                    if not np.isfinite(Bk[a, c]):
                        fin = False
                for i in range(nx):
                    if not np.isfinite(PCt[i, a]):
                        fin = False
            if not fin:
                isbad = True
            if isbad:
                for i in range(nx):
                    for a in range(ny):
                        K[i, a] = 0.0
            elif not _solve_t(Bk, PCt, K, lu, rhs):
                isbad = True
                for i in range(nx):
                    for a in range(ny):
                        K[i, a] = 0.0
            for i in range(nx):
                s = 0.0
                for a in range(ny):
                    Ksum[b, i, a] += K[i, a]
                    s += K[i, a] * e[a]
                xh[i] = x[i] + s
            _matmul(K, C, KC)
            for i in range(nx):
                for j in range(nx):
                    IKC[i, j] = (1.0 if i == j else 0.0) - KC[i, j]
            _matmul(IKC, P, T1)
            for i in range(nx):
                for a in range(ny):
                    KR[i, a] = K[i, a] * R[b, a]
            for i in range(nx):  # Ph = T1 IKC^T + KR K^T, symmetric: the upper triangle, mirrored
                for j in range(i, nx):
                    s = 0.0
                    for q in range(nx):
                        s += T1[i, q] * IKC[j, q]
                    s2 = 0.0
                    for a in range(ny):
                        s2 += KR[i, a] * K[j, a]
                    Ph[i, j] = s + s2
                    Ph[j, i] = s + s2
            fj_model(t, xh, uk, p, dx, k1, A)  # A = df/dx and k1 = f, the first RK4 stage from xh
            for i in range(nx):
                for j in range(nx):
                    Ad[i, j] = A[i, j] * (0.5 * dt)
            _taylor4(Ad, half, T1, T2)
            _matmul(half, half, phi)
            for i in range(nx):  # mid = half Q half^T, end = phi Q phi^T with Q = diag(FF)
                for j in range(nx):
                    s = 0.0
                    s2 = 0.0
                    for r in range(nq):
                        q = qi[r]
                        s += half[i, q] * FF[b, q] * half[j, q]
                        s2 += phi[i, q] * FF[b, q] * phi[j, q]
                    mid[i, j] = s
                    endm[i, j] = s2
            for i in range(nx):
                for j in range(nx):
                    qd[i, j] = (dt / 6.0) * (((FF[b, i] if i == j else 0.0) + 4.0 * mid[i, j]) + endm[i, j])
            _matmul(phi, Ph, T1)
            for i in range(nx):  # P = T1 phi^T + qd, symmetric: the upper triangle, mirrored
                for j in range(i, nx):
                    s = 0.0
                    for q in range(nx):
                        s += T1[i, q] * phi[j, q]
                    s = s + 0.5 * (qd[i, j] + qd[j, i])
                    P[i, j] = s
                    P[j, i] = s
            if isbad:
                for i in range(nx):
                    for j in range(nx):
                        P[i, j] = 1.0 if i == j else 0.0
            for j in range(nu):
                um[j] = u12[k, j]
            _rk4_from(t, xh, um, u[k + 1], p, dt, k1, k2, k3, k4, xs, x)
        bad[b] = isbad
'''
