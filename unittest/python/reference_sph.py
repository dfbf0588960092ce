"""Brute-force O(N^2) numpy implementation of doc/theory.md sections 2-6, independent of
the C++ code: given positions, velocities, masses, energies and the smoothing
lengths that fix disph/h chose, it evaluates every pair of the box (minimum image)
and returns the SPH sums, accelerations and energy rates the plugin must reproduce.
"""
import numpy as np

SUPPORT = 2.0


def kernel_shape(kind, s):
    """w(s), dw/ds for W = sigma/h^D w(s), support s < 2."""
    s = np.asarray(s, dtype=float)
    inside = s < SUPPORT
    if kind == "cubic":
        w = np.where(s < 1, 1 - 1.5 * s**2 + 0.75 * s**3, 0.25 * (2 - s) ** 3)
        dw = np.where(s < 1, -3 * s + 2.25 * s**2, -0.75 * (2 - s) ** 2)
    elif kind == "wendland2":
        q = 0.5 * s
        w = (1 - q) ** 4 * (1 + 4 * q)
        dw = -10 * q * (1 - q) ** 3
    elif kind == "wendland4":
        q = 0.5 * s
        w = (1 - q) ** 6 * (1 + 6 * q + 35 / 3 * q**2)
        dw = -28 / 3 * q * (1 - q) ** 5 * (1 + 5 * q)
    else:
        raise ValueError(kind)
    return np.where(inside, w, 0.0), np.where(inside, dw, 0.0)


def sigma(kind, dim):
    return {
        ("cubic", 3): 1 / np.pi, ("cubic", 2): 10 / (7 * np.pi),
        ("wendland2", 3): 21 / (16 * np.pi), ("wendland2", 2): 7 / (4 * np.pi),
        ("wendland4", 3): 495 / (256 * np.pi), ("wendland4", 2): 9 / (4 * np.pi),
    }[(kind, dim)]


def unit_ball(dim):
    return 4 * np.pi / 3 if dim == 3 else np.pi


def separations(x, box_lengths, periodic):
    """r_i - r_j for all pairs, minimum image along periodic axes."""
    d = x[:, None, :] - x[None, :, :]
    for k in range(3):
        if periodic[k]:
            L = box_lengths[k]
            d[..., k] -= L * np.round(d[..., k] / L)
    return d


def evaluate(x, v, mass, esph, gamma, h, dim, box_lengths, periodic, formulation="disph",
             kernel="cubic", tc92=True, alpha=0.0, beta=3.0, balsara=False, exponent=1.0,
             conduction=0.0, conduction_signal="price", alpha_i=None):
    """Sums, forces m a, and m du/dt for every particle (doc/theory.md, sections 5, 6);
    ``conduction`` = alpha_u of the artificial conduction (its share of m du/dt is
    also returned alone, as ``conduction_desph``); ``alpha_i``: per-particle alpha of
    a time-dependent switch (alpha_ij their mean, times the Balsara factor with
    ``balsara``), used where alpha > 0. Also returns div v, |curl v| and the signal
    velocity max(2 c_i, max_j c_i + c_j - beta min(w_ij, 0))."""
    n = len(mass)
    d = separations(np.asarray(x, float), box_lengths, periodic)
    r = np.sqrt((d**2).sum(-1))
    sg = sigma(kernel, dim)
    u = esph / mass
    # disph: x = ((gamma-1) m u)^k (k = 1: Saitoh & Makino's pressure-energy form)
    xw = ((gamma - 1) * esph) ** exponent if formulation == "disph" else mass.copy()
    xtw = np.ones(n) if formulation == "disph" else mass.copy()

    def W_and_dh(hh):   # hh broadcast along rows (h_i)
        s = r / hh
        w, dw = kernel_shape(kernel, s)
        W = sg / hh**dim * w
        dWdh = -sg / hh ** (dim + 1) * (dim * w + s * dw)
        return W, dWdh

    def grad(hh):       # dW/dr used for gradients, TC92 core for the cubic spline
        s = r / hh
        _, dw = kernel_shape(kernel, s)
        if tc92 and kernel == "cubic":
            dw = np.where(s < 2 / 3, -1.0, dw)
        return sg / hh ** (dim + 1) * dw

    Wi, dWi = W_and_dh(h[:, None])
    y = Wi @ xw
    yt = Wi @ xtw
    dy = dWi @ xw
    dyt = dWi @ xtw
    number_density = Wi.sum(1)
    A = (h / (dim * yt)) * dy / (1 + h / (dim * yt) * dyt)
    P = (gamma - 1) * esph * y / xw if formulation == "disph" else (gamma - 1) * y * u
    rho = y * mass / xw if formulation == "disph" else y
    q = xw * P / y**2
    c = np.sqrt(gamma * (gamma - 1) * u)

    gi = grad(h[:, None])          # dW/dr(r_ij, h_i)
    gj = grad(h[None, :])          # dW/dr(r_ij, h_j)
    np.fill_diagonal(gi, 0.0)
    np.fill_diagonal(gj, 0.0)
    cij = q[:, None] * (xw[None, :] - xtw[None, :] * A[:, None])
    cji = cij.T
    rinv = np.where(r > 0, 1.0 / np.where(r > 0, r, 1.0), 0.0)
    dv = v[:, None, :] - v[None, :, :]
    dvdr = (dv * d).sum(-1)

    fpair = -(cij * gi + cji * gj) * rinv
    dedt = (cij * gi * rinv * dvdr).sum(1)
    # div v and curl v with xt weights (Balsara switch, time-dependent alpha)
    gvec = (xtw[None, :] * gi * rinv)[..., None] * d
    divv = -(gvec * dv).sum(-1).sum(1) / yt
    curl = np.cross(dv, gvec).sum(1)
    curlv = np.sqrt((curl**2).sum(-1)) / yt
    w = dvdr * rinv
    inside_i = (r < SUPPORT * h[:, None]) & ~np.eye(n, dtype=bool)
    vsig_pair = c[:, None] + c[None, :] - beta * np.minimum(w, 0)
    signal_velocity = np.maximum(2 * c, np.where(inside_i, vsig_pair, 0).max(1))
    if alpha > 0:
        base = 0.5 * (alpha_i[:, None] + alpha_i[None, :]) if alpha_i is not None else alpha * np.ones((n, n))
        if balsara:
            B = np.abs(divv) / (np.abs(divv) + curlv + 1e-4 * c / h)
            aij = base * 0.5 * (B[:, None] + B[None, :])
        else:
            aij = base
        vsig = c[:, None] + c[None, :] - beta * np.minimum(w, 0)
        Pi = np.where(w < 0, -aij * vsig * w / (rho[:, None] + rho[None, :]), 0.0)
        mm = mass[:, None] * mass[None, :]
        gbar = 0.5 * (gi + gj)
        fpair = fpair - mm * Pi * gbar * rinv
        dedt = dedt + (0.5 * mm * Pi * gbar * rinv * dvdr).sum(1)
    dedt_conduction = np.zeros(n)
    if conduction > 0:
        rhobar = 0.5 * (rho[:, None] + rho[None, :])
        if conduction_signal == "price":
            vsig_u = np.sqrt(np.abs(P[:, None] - P[None, :]) / rhobar)
        else:
            vsig_u = np.abs(dvdr * rinv)
        gbar_abs = 0.5 * np.abs(gi + gj)
        du = u[:, None] - u[None, :]
        mm = mass[:, None] * mass[None, :]
        dedt_conduction = (-conduction * mm * vsig_u * du * gbar_abs / rhobar).sum(1)
        dedt = dedt + dedt_conduction
    force = (fpair[..., None] * d).sum(1)
    support = SUPPORT * h
    neighbors = ((r < support[:, None]) & ~np.eye(n, dtype=bool)).sum(1)
    measure = unit_ball(dim) * (2 * h) ** dim * yt / xtw
    return dict(y=y, yt=yt, A=A, P=P, rho=rho, force=force, desph=dedt, conduction_desph=dedt_conduction,
                number_density=number_density,
                neighbors=neighbors, measure=measure, r=r, divv=divv, curlv=curlv, c=c,
                signal_velocity=signal_velocity)


def _rk4(rate, alpha, dt, substeps):
    k = dt / substeps
    for _ in range(substeps):
        k1 = rate(alpha)
        k2 = rate(alpha + 0.5 * k * k1)
        k3 = rate(alpha + 0.5 * k * k2)
        k4 = rate(alpha + k * k3)
        alpha = alpha + k / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return alpha


def mm97_step(alpha, divv, c, h, dt, alpha_min=0.1, alpha_max=1.0, decay=0.1, substeps=400):
    """One step of d alpha/dt = -(alpha - alpha_min) C c/h + max(-div v, 0)(alpha_max - alpha)
    (Morris & Monaghan 1997 with Rosswog's source), the coefficients held at the end
    of the step, by brute-force RK4 sub-steps."""
    source = np.maximum(-divv, 0.0)
    return _rk4(lambda a: -(a - alpha_min) * decay * c / h + source * (alpha_max - a), alpha, dt, substeps)


def cd10_step(alpha, divv, curlv, divv_before, h, vsig, dt, alpha_min=0.0, alpha_max=2.0, decay=0.05,
              substeps=400):
    """One step of Cullen & Dehnen (2010) in the package's form: d(div v)/dt from the
    change of div v over the step, xi = (div v)^2/((div v)^2 + |curl v|^2),
    A = xi max(-d(div v)/dt, 0) where div v < 0 (else 0), alpha_loc = alpha_max (2h)^2 A/((v_sig/2)^2 + (2h)^2 A);
    alpha takes max(alpha_loc, alpha_min) where that is larger, else relaxes to it as
    d alpha/dt = -(alpha - target) l v_sig/(2h) (RK4 sub-steps)."""
    denom = divv**2 + curlv**2
    xi = np.where(denom > 0, divv**2 / np.where(denom > 0, denom, 1.0), 0.0)
    A = np.where(divv < 0, xi * np.maximum(-(divv - divv_before) / dt, 0.0), 0.0)
    q = (2 * h) ** 2 * A
    loc = alpha_max * q / ((0.5 * vsig) ** 2 + q)
    target = np.maximum(loc, alpha_min)
    relaxed = _rk4(lambda a: -(a - target) * decay * vsig / (2 * h), alpha, dt, substeps)
    return np.where(alpha <= target, target, relaxed)
