#!/usr/bin/python3
"""Reference incident radiation G(x) = Int L(x, w) dw in steady, non-scattering graded-index
scenes with cold walls, by a method independent of the solver: each direction's backward
ray is traced with the ray equation, so nothing is shared with its grid or ordinates.

Equation: along a ray d(L/eta^2)/ds = kappa (B - L/eta^2); with cold walls and B = 1
    L(x, w) = eta(x)^2 (1 - exp(-tau)),   tau = Int kappa ds on the ray from x along -w
until it leaves the box (2D scenes: until (x, y) leaves the square; eta w_z is conserved).
A ray that never leaves (in a 2D lens the steep ones) has tau = infinity where kappa > 0,
so L = eta^2: G_trapped is that part of G.

Method: in dt = ds / eta the ray equation d/ds(eta dr/ds) = grad eta reads dr/dt = p,
dp/dt = eta grad eta, dtau/dt = kappa eta (p = eta dr/ds): fixed-step RK4 over all
directions at once, analytic grad eta. A step that crosses, or only grazes, the lens rim
or a wall is cut there (regula falsi on the RK4 step length), so the kink of grad eta at
the rim never lies inside a step. Outside the lens eta = 1: straight rays, tau closed form.
Accuracy: |p| = eta to 1e-11, step halving moves G < 2e-7 (--selftest).
Angles: L jumps where a ray grazes something, and a rule converges only if the jump is on
its end: the lens silhouette from outside (a grazing ray is bent up to 90 deg), the
trapping threshold in a 2D lens (closed form: in-lens orbits are ellipses), the corners
for straight rays; sqrt maps where L ~ sqrt (grazing the rim). In the bump a ray with
p_z above eta on a wall turns on it, so L jumps on curves not known: there w_z is split
at the lowest and highest eta on the walls and phi is adaptive Gauss-Kronrod. Kinks left
inside rules (rays through a corner after the lens) make convergence algebraic, ~n^-2:
G_error is the larger of the last two changes on doubling the angular resolution n.

Usage: curved_rays.py [--selftest] [--out FILE] [--procs N]
"""
import argparse
import json
import math
import sys
import time
from multiprocessing import Pool

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.integrate import dblquad
from scipy.special import erf, erfc

SHEET_X, SHEET_W = -1.25, 0.1  # kappa = exp(-((x - SHEET_X)/SHEET_W)^2)
GRAZE = 1e-10  # a ray whose boundary function peaks within this of 0 touches the boundary
TAU_STOP = 18.0  # exp(-18) ~ 1.5e-8: the ray has forgotten the wall


# ---------------------------------------------------------------- scenes
class Scene:
    """dim: 2 (z-invariant, box in x, y) or 3. lens: eta = 1 outside the unit circle/sphere at
    the origin, and the curved part is traced only inside it."""
    lens = False
    h = 0.01  # RK4 step in t (= s / eta)
    step_rel = 1e-9  # bound on G's relative change when h is halved (--selftest)

    def __init__(self, name, dim, lo, hi):
        self.name, self.dim = name, dim
        self.lo, self.hi = np.array(lo, float), np.array(hi, float)

    def rho2(self, r):  # squared distance from the lens axis / centre
        return np.sum(r[:, :self.dim] ** 2, axis=1)

    def boundaries(self):  # functions (r, p) -> (f, df/dt): f > 0 is outside
        if self.lens:
            k = self.dim
            return [lambda r, p: (np.sum(r[:, :k] ** 2, axis=1) - 1.0, 2.0 * np.sum(r[:, :k] * p[:, :k], axis=1))]
        out = []
        for i in range(self.dim):
            out.append(lambda r, p, i=i: (r[:, i] - self.hi[i], p[:, i]))
            out.append(lambda r, p, i=i: (self.lo[i] - r[:, i], -p[:, i]))
        return out

    def box_exit(self, P, D):  # length of the straight ray P + s D inside the box
        ell = np.full(len(P), np.inf)
        for i in range(self.dim):
            d = D[:, i]
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.where(d > 0, (self.hi[i] - P[:, i]) / d, np.where(d < 0, (self.lo[i] - P[:, i]) / d, np.inf))
            ell = np.minimum(ell, s)
        return np.maximum(ell, 0.0)


class Lens(Scene):
    """Luneburg lens eta = sqrt(2 - rho^2) in rho < 1 (cylinder about z in 2D, sphere in 3D)."""
    lens = True

    def __init__(self, name, dim, sheet):
        half = [1.5] * dim
        super().__init__(name, dim, [-h for h in half], half)
        self.sheet = sheet  # True: kappa = Gaussian sheet; False: kappa = 0.5
        rho = "x^2 + y^2" if dim == 2 else "x^2 + y^2 + z^2"
        self.eta_expr = f"sqrt(2 - ({rho}))"
        self.eta_region = f"{rho} < 1 (eta = 1 elsewhere, continuous at the rim)"
        self.kappa_expr = "exp(-((x + 1.25)/0.1)^2)" if sheet else "0.5"

    def eta0(self, P):
        rho2 = float(np.sum(np.asarray(P[:self.dim], float) ** 2))
        return math.sqrt(2.0 - rho2) if rho2 < 1 else 1.0

    def eta_grad(self, r):  # the inner branch, continued past the rim (steps are cut there)
        e2 = np.maximum(2.0 - self.rho2(r), 1e-12)
        eta = np.sqrt(e2)
        g = -r / eta[:, None]
        if self.dim == 2:
            g[:, 2] = 0.0
        return eta, g

    def kappa(self, r):
        return np.exp(-((r[:, 0] - SHEET_X) / SHEET_W) ** 2) if self.sheet else np.full(len(r), 0.5)

    def straight_tau(self, P, D, ell):  # eta = 1 outside the lens: a straight segment
        if not self.sheet:
            return 0.5 * ell
        dx = D[:, 0]
        a = (P[:, 0] - SHEET_X) / SHEET_W
        b = (P[:, 0] + dx * ell - SHEET_X) / SHEET_W
        diff = np.where((a > 0) & (b > 0), erfc(a) - erfc(b),
                        np.where((a < 0) & (b < 0), erfc(-b) - erfc(-a), erf(b) - erf(a)))
        small = np.abs(b - a) < 1e-6
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = 0.5 * math.sqrt(math.pi) * SHEET_W * diff / dx
        mid = np.exp(-(0.5 * (a + b)) ** 2) * ell
        return np.where(small, mid, tau)


class Smooth(Scene):
    """Smooth eta and kappa everywhere in the box: the whole ray is integrated."""

    def __init__(self, name, dim, lo, hi, eta_grad, kappa, eta_expr, kappa_expr):
        super().__init__(name, dim, lo, hi)
        self._eg, self._k = eta_grad, kappa
        self.eta_expr, self.kappa_expr, self.eta_region = eta_expr, kappa_expr, None

    def eta_grad(self, r):
        return self._eg(r)

    def kappa(self, r):
        return self._k(r)

    def eta0(self, P):
        return float(self._eg(np.array([list(P) + [0.0] * (3 - len(P))], float))[0][0])


def bump_eta_grad(r):
    g = np.exp(-((r[:, 0] - 0.5) ** 2 + (r[:, 1] - 0.5) ** 2) / 0.05)
    eta = 1.0 + 0.5 * g
    grad = np.zeros_like(r)
    grad[:, 0] = -0.5 * g * 2.0 * (r[:, 0] - 0.5) / 0.05
    grad[:, 1] = -0.5 * g * 2.0 * (r[:, 1] - 0.5) / 0.05
    return eta, grad


def uniform_eta_grad(r):
    return np.ones(len(r)), np.zeros_like(r)


def linear_eta_grad(r):  # eta = 1 + 0.5 y (self-test)
    g = np.zeros_like(r)
    g[:, 1] = 0.5
    return 1.0 + 0.5 * r[:, 1], g


SCENES = {
    "lens_2d": Lens("lens_2d", 2, sheet=True),
    "bump_2d": Smooth("bump_2d", 2, [0, 0], [1, 1], bump_eta_grad, lambda r: np.ones(len(r)),
                      "1 + 0.5 * exp(-((x - 0.5)^2 + (y - 0.5)^2)/0.05)", "1"),
    "lens_3d": Lens("lens_3d", 3, sheet=True),
    "lens_2d_thick": Lens("lens_2d_thick", 2, sheet=False),
}
LENS_POINTS = [(-0.5, 0.0), (0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.2, 0.0), (1.4, 0.0), (1.0, 0.3), (0.0, 0.5), (1.2, -0.4)]
SCENES["bump_2d"].step_rel = 2e-7
POINTS = {
    "lens_2d": LENS_POINTS,
    "bump_2d": [(0.5, 0.5), (0.25, 0.5), (0.1, 0.1), (0.75, 0.6), (0.5, 0.9), (0.3, 0.7)],
    "lens_3d": [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.2, 0.0, 0.0), (1.0, 0.3, 0.0), (0.5, 0.2, 0.3)],
    "lens_2d_thick": LENS_POINTS,
}


# ---------------------------------------------------------------- ray integration
def rhs(scene, r, p):
    eta, g = scene.eta_grad(r)
    return p, eta[:, None] * g, scene.kappa(r) * eta


def rk4(scene, r, p, tau, h):
    h = np.asarray(h, float)
    hv = h[:, None] if h.ndim else h
    a_r, a_p, a_t = rhs(scene, r, p)
    b_r, b_p, b_t = rhs(scene, r + 0.5 * hv * a_r, p + 0.5 * hv * a_p)
    c_r, c_p, c_t = rhs(scene, r + 0.5 * hv * b_r, p + 0.5 * hv * b_p)
    d_r, d_p, d_t = rhs(scene, r + hv * c_r, p + hv * c_p)
    return (r + hv / 6.0 * (a_r + 2 * b_r + 2 * c_r + d_r), p + hv / 6.0 * (a_p + 2 * b_p + 2 * c_p + d_p),
            tau + h / 6.0 * (a_t + 2 * b_t + 2 * c_t + d_t))


def illinois(g, a, b, ga, gb, iters=40, tol=1e-15):
    """Vectorized regula falsi (Illinois) for g(x) = 0 with g(a) <= 0 < g(b) or the reverse."""
    x, gx = b.copy(), gb.copy()
    for _ in range(iters):
        den = gb - ga
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(den != 0, (a * gb - b * ga) / den, 0.5 * (a + b))
        x = np.clip(x, np.minimum(a, b), np.maximum(a, b))
        gx = g(x)
        flip = gx * gb < 0
        a, ga = np.where(flip, b, a), np.where(flip, gb, 0.5 * ga)
        b, gb = x, gx
        if np.all(np.abs(gx) < tol):
            break
    return x, gx


def integrate(scene, r, p, tau, h=None, t_max=np.inf, tau_stop=np.inf):
    """Advance rays until they cross a boundary of scene.boundaries() (the state there is
    returned), reach tau_stop, or run past t_max. status: 0 crossed, 1 past t_max, 2 tau_stop.
    A crossing inside a step, also a graze (f < 0 at both ends, a maximum > 0 between), is
    found on the RK4 step itself as a function of its length: grazes at once (the ray may
    go on), plain crossings all together at the end."""
    h = h or scene.h
    n = len(r)
    r_out, p_out, tau_out = r.copy(), p.copy(), tau.copy()
    status = np.ones(n, int)
    bnds = scene.boundaries()
    idx = np.arange(n)
    t = 0.0
    fin = []  # (ray ids, state before the step, step to a graze or inf, crossed-boundary flags)
    while len(idx) and t < t_max:
        r1, p1, tau1 = rk4(scene, r, p, tau, h)
        hx = np.full(len(idx), np.inf)  # step to a graze exit
        over = np.zeros((len(bnds), len(idx)), bool)
        for j, fb in enumerate(bnds):
            (f0, d0), (f1, d1) = fb(r, p), fb(r1, p1)
            over[j] = f1 > 0
            graze = ~over[j] & (d0 > 0) & (d1 < 0) & (np.maximum(f0, f1) > -0.5 * h * (d0 - d1))
            if graze.any():  # the maximum of f in the step: where df/dt = 0
                c = np.nonzero(graze)[0]
                rc, pc, tc = r[c], p[c], tau[c]
                tp, _ = illinois(lambda x: -fb(*rk4(scene, rc, pc, tc, x)[:2])[1], np.zeros(len(c)),
                                 np.full(len(c), h), -d0[c], -d1[c])
                fp = fb(*rk4(scene, rc, pc, tc, tp)[:2])[0]
                touch = (fp > -GRAZE) & (fp <= 0)  # within round-off of tangent: it leaves there
                hx[c[touch]] = np.minimum(hx[c[touch]], tp[touch])
                hit = fp > 0
                c, tp, fp = c[hit], tp[hit], fp[hit]
                if len(c):
                    rc, pc, tc = r[c], p[c], tau[c]
                    x, _ = illinois(lambda x: fb(*rk4(scene, rc, pc, tc, x)[:2])[0], np.zeros(len(c)), tp, f0[c], fp)
                    hx[c] = np.minimum(hx[c], x)
        crossed = np.isfinite(hx) | over.any(axis=0)
        if crossed.any():
            fin.append((idx[crossed], r[crossed], p[crossed], tau[crossed], hx[crossed], over[:, crossed]))
        stop = ~crossed & (tau1 >= tau_stop)
        gi = idx[stop]
        r_out[gi], p_out[gi], tau_out[gi], status[gi] = r1[stop], p1[stop], tau1[stop], 2
        keep = ~(crossed | stop)
        idx, r, p, tau = idx[keep], r1[keep], p1[keep], tau1[keep]
        t += h
    r_out[idx], p_out[idx], tau_out[idx] = r, p, tau
    if fin:
        gi, rc, pc, tc, hx, over = (np.concatenate(x, axis=-1 if k == 5 else 0) for k, x in enumerate(zip(*fin)))
        for j, fb in enumerate(bnds):
            c = np.nonzero(over[j])[0]
            if len(c):
                rj, pj, tj = rc[c], pc[c], tc[c]
                f0 = fb(rj, pj)[0]
                f1 = fb(*rk4(scene, rj, pj, tj, h)[:2])[0]
                x, _ = illinois(lambda x: fb(*rk4(scene, rj, pj, tj, x)[:2])[0], np.zeros(len(c)), np.full(len(c), h),
                                f0, f1)
                hx[c] = np.minimum(hx[c], x)
        rr, pp, tt = rk4(scene, rc, pc, tc, hx)
        r_out[gi], p_out[gi], tau_out[gi], status[gi] = rr, pp, tt, 0
    return r_out, p_out, tau_out, status


def invariant_error(scene, r, p):  # | |p| - eta |, 0 where no curved part was traced
    if len(r) == 0:
        return 0.0
    eta, _ = scene.eta_grad(r)
    return float(np.max(np.abs(np.linalg.norm(p, axis=1) - eta)))


def trace(scene, P0, D, h=None):
    """Optical depth of the backward rays from P0 (3-vector) along unit directions D.
    Returns tau, trapped mask, max | |p| - eta | over the curved parts."""
    n = len(D)
    P = np.broadcast_to(np.asarray(P0, float), (n, 3)).copy()
    if not scene.lens:
        eta0 = scene.eta_grad(P[:1])[0][0]
        r, p, tau, st = integrate(scene, P, eta0 * D, np.zeros(n), h, tau_stop=TAU_STOP)
        tau[st == 2] = np.inf
        return tau, st == 1, invariant_error(scene, r, p)
    dim = scene.dim
    A = np.sum(D[:, :dim] ** 2, axis=1)
    B = np.sum(P[:, :dim] * D[:, :dim], axis=1)
    C = float(np.sum(np.asarray(P0, float)[:dim] ** 2)) - 1.0
    tau = np.zeros(n)
    start = P.copy()
    if C < 0:
        curved = np.ones(n, bool)
    else:  # outside or on the rim: a straight line to the lens or to a wall
        disc = B * B - A * C
        curved = (B < 0) & (disc > 0) & (A > 0)
        s_in = np.zeros(n)
        with np.errstate(invalid="ignore", divide="ignore"):
            s_in[curved] = (-B[curved] - np.sqrt(disc[curved])) / A[curved]
        s_in = np.maximum(s_in, 0.0)
        ell = scene.box_exit(P, D)
        miss = ~curved
        tau[miss] = scene.straight_tau(P[miss], D[miss], ell[miss])
        tau[curved] = scene.straight_tau(P[curved], D[curved], s_in[curved])
        start[curved] = P[curved] + s_in[curved, None] * D[curved]
    trapped = np.zeros(n, bool)
    err = 0.0
    c = np.nonzero(curved)[0]
    if len(c):
        eta_s, _ = scene.eta_grad(start[c])
        # in the lens the orbits are ellipses of period 2 pi in t: an exit comes within pi
        r, p, t_in, st = integrate(scene, start[c], eta_s[:, None] * D[c], np.zeros(len(c)), h, t_max=1.25 * math.pi)
        err = invariant_error(scene, r[st == 0], p[st == 0])
        trapped[c[st == 1]] = True
        ex = st == 0
        ce = c[ex]
        Dout = p[ex] / np.linalg.norm(p[ex], axis=1)[:, None]
        ell = scene.box_exit(r[ex], Dout)
        tau[ce] += t_in[ex] + scene.straight_tau(r[ex], Dout, ell)
    tau[trapped] = np.inf
    return tau, trapped, err


# ---------------------------------------------------------------- angular quadrature
def gl(n, a, b):
    x, w = leggauss(n)
    return 0.5 * (a + b) + 0.5 * (b - a) * x, 0.5 * (b - a) * w


def sqrt_end(n, a, b):
    """Nodes on [a, b] for f ~ sqrt(x - a) at a: x = a + (b - a) v^2."""
    v, wv = gl(n, 0.0, 1.0)
    return a + (b - a) * v ** 2, 2.0 * (b - a) * v * wv


def sqrt_both(n, a, b):
    """Nodes on [a, b] for sqrt behaviour at both ends: x = c + h sin(pi u / 2)."""
    u, wu = gl(n, -1.0, 1.0)
    c, hw = 0.5 * (a + b), 0.5 * (b - a)
    return c + hw * np.sin(0.5 * math.pi * u), hw * 0.5 * math.pi * np.cos(0.5 * math.pi * u) * wu


def dirs_2d(mu, phi):
    s = np.sqrt(np.maximum(1.0 - mu * mu, 0.0))
    return np.stack([s * np.cos(phi), s * np.sin(phi), mu], axis=1)


def split_circle(u0, v0, lo, hi, n):
    """About 2n Gauss nodes in the angle phi of the (u, v) plane, in panels split where a
    straight ray from (u0, v0) meets a corner of [lo, hi] (L has a kink there)."""
    cuts = sorted(math.atan2(v - v0, u - u0) % (2 * math.pi) for u in (lo[0], hi[0]) for v in (lo[1], hi[1]))
    edges = cuts + [cuts[0] + 2 * math.pi]
    nodes = [gl(max(8, int(math.ceil(n * (b - a) / math.pi))), a, b) for a, b in zip(edges[:-1], edges[1:])]
    return np.concatenate([x for x, _ in nodes]), np.concatenate([w for _, w in nodes])


def quadrature(scene, P0, n):
    """Backward directions D, weights (sum = 4 pi less the trapped part) and the trapped
    measure (directions whose ray never leaves, closed form), for angular resolution n."""
    P0 = np.asarray(P0, float)
    if scene.dim == 2:  # mu = w_z >= 0, weights doubled (z -> -z symmetry)
        rho0 = math.hypot(P0[0], P0[1])
        D, W = [], []
        trapped = 0.0
        if scene.lens and rho0 < 1:
            phi, wphi = split_circle(P0[0], P0[1], scene.lo, scene.hi, n)
            a = rho0 ** 2
            beta = (P0[0] * np.cos(phi) + P0[1] * np.sin(phi)) ** 2
            kstar = (1 - a) / (1 - a + beta)  # in-plane p^2 below which the orbit stays in rho < 1
            mustar = np.sqrt(1 - kstar / (2 - a))
            v, wv = gl(n, 0.0, 1.0)
            for k in range(len(phi)):  # mu* - mu = mu* v^2: the sqrt behaviour of grazing exits
                mu = mustar[k] * (1 - v ** 2)
                D.append(dirs_2d(mu, np.full(n, phi[k])))
                W.append(2 * wphi[k] * 2 * mustar[k] * v * wv)
            trapped = float(np.sum(2 * wphi * (1 - mustar)))
        else:
            mu, wmu = gl(n, 0.0, 1.0)
            pieces = []
            if scene.lens:  # the silhouette of the lens, then straight rays split at the corners
                pc = math.atan2(-P0[1], -P0[0])
                al = math.asin(min(1.0, 1.0 / rho0))
                pieces.append(sqrt_both(n, pc - al, pc + al))
                lo, hi = pc + al, pc + 2 * math.pi - al
                cuts = []
                for cx in (scene.lo[0], scene.hi[0]):
                    for cy in (scene.lo[1], scene.hi[1]):
                        ang = math.atan2(cy - P0[1], cx - P0[0])
                        ang = lo + (ang - lo) % (2 * math.pi)
                        if lo < ang < hi:
                            cuts.append(ang)
                edges = [lo] + sorted(cuts) + [hi]
                for e0, e1 in zip(edges[:-1], edges[1:]):
                    k = max(8, int(math.ceil(n * (e1 - e0) / math.pi)))
                    pieces.append(gl(k, e0, e1))
            else:
                m = 2 * n
                pieces.append((2 * math.pi * (np.arange(m) + 0.5) / m, np.full(m, 2 * math.pi / m)))
            for phi, wphi in pieces:
                PH, MU = np.meshgrid(phi, mu, indexing="ij")
                D.append(dirs_2d(MU.ravel(), PH.ravel()))
                W.append(2 * np.outer(wphi, wmu).ravel())
        return np.concatenate(D), np.concatenate(W), trapped
    # 3D: polar axis e toward the lens centre, so the silhouette is mu = cos(alpha)
    r0 = float(np.linalg.norm(P0))
    if r0 < 1:  # axis x, phi split where straight rays meet the edges along x
        e, e1, e2 = np.eye(3)
        mus = [gl(n, -1.0, 1.0)]
        phi, wphi = split_circle(P0[1], P0[2], scene.lo[1:], scene.hi[1:], n)
    else:
        e = -P0 / r0
        ca = math.sqrt(max(0.0, 1 - 1 / r0 ** 2))
        mus = [gl(n, -1.0, ca), sqrt_end(n, ca, 1.0)]
        e1 = np.cross(e, [0.0, 0.0, 1.0]) if abs(e[2]) < 0.9 else np.cross(e, [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(e, e1)
        m = 2 * n
        phi, wphi = 2 * math.pi * (np.arange(m) + 0.5) / m, np.full(m, 2 * math.pi / m)
    D, W = [], []
    for mu, wmu in mus:
        PH, MU = np.meshgrid(phi, mu, indexing="ij")
        MU, PH = MU.ravel(), PH.ravel()
        s = np.sqrt(np.maximum(1 - MU * MU, 0.0))
        D.append(MU[:, None] * e + s[:, None] * (np.cos(PH)[:, None] * e1 + np.sin(PH)[:, None] * e2))
        W.append(np.outer(wphi, wmu).ravel())
    return np.concatenate(D), np.concatenate(W), 0.0


# Gauss-Kronrod 7-15 on [-1, 1] (QUADPACK qk15)
_XK = np.array([0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                0.207784955007898467600689403773245, 0.0])
_WK = np.array([0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                0.204432940075298892414161999234649, 0.209482141084727828012999174891714])
_WG = np.array([0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                0.381830050505118944950369775488975, 0.417959183673469387755102040816327])
GK_X = np.concatenate([-_XK[:-1], _XK[::-1]])
GK_WK = np.concatenate([_WK[:-1], _WK[::-1]])
GK_WG = np.zeros(15)
GK_WG[[1, 3, 5, 7, 9, 11, 13]] = np.concatenate([_WG, _WG[2::-1]])


SPLIT = 8


def phi_lines(scene, P0, mus, h=None, tol=1e-9, wmin=1e-7):
    """Int_0^2pi L(mu, phi) dphi for each mu, adaptive Gauss-Kronrod 7-15 in phi (L jumps
    where a ray grazes a wall or turns on it); the first cuts at the straight-ray corners.
    A panel is kept when |K15 - G7| < tol or it is narrower than wmin. Returns the
    integrals and the sums of |K15 - G7| kept."""
    e2 = scene.eta0(P0) ** 2
    cuts = sorted(math.atan2(cy - P0[1], cx - P0[0]) % (2 * math.pi) for cx in (scene.lo[0], scene.hi[0])
                  for cy in (scene.lo[1], scene.hi[1]))
    edges = [cuts[-1] - 2 * math.pi] + cuts
    e = []
    for a, b in zip(edges[:-1], edges[1:]):
        e += [a, 0.5 * (a + b)]
    e = np.array(e + [edges[-1]])
    nl = len(mus)
    A, B = np.tile(e[:-1], nl), np.tile(e[1:], nl)
    line = np.repeat(np.arange(nl), len(e) - 1)
    total, err = np.zeros(nl), np.zeros(nl)
    while len(A):
        mid, hw = 0.5 * (A + B), 0.5 * (B - A)
        phi = (mid[:, None] + hw[:, None] * GK_X[None, :]).ravel()
        tau, _, _ = trace(scene, P0, dirs_2d(np.repeat(mus[line], 15), phi), h)
        L = (e2 * -np.expm1(-tau)).reshape(-1, 15)
        K, E = hw * (L @ GK_WK), np.abs(hw * (L @ (GK_WK - GK_WG)))
        done = (E < tol) | (hw < wmin)
        np.add.at(total, line[done], K[done])
        np.add.at(err, line[done], E[done])
        m = ~done  # split a failed panel in SPLIT (few passes: each pass costs a whole trace)
        f = np.arange(SPLIT + 1) / SPLIT
        cut = A[m][:, None] + (B[m] - A[m])[:, None] * f[None, :]
        A, B, line = cut[:, :-1].ravel(), cut[:, 1:].ravel(), np.repeat(line[m], SPLIT)
    return total, err


def incident_nested(scene, P0, n, h=None):
    """G for a smooth 2D scene: outer Gauss-Legendre in mu = w_z, inner adaptive in phi.
    With p_z = eta0 mu > eta on a wall the ray cannot reach that part of it: between the
    lowest and highest eta on the walls L jumps with mu and phi; above, every ray is trapped."""
    s = np.linspace(0.0, 1.0, 4001)
    wall = np.concatenate([np.stack([np.full_like(s, x), s], 1) for x in (0.0, 1.0)] +
                          [np.stack([s, np.full_like(s, y)], 1) for y in (0.0, 1.0)])
    wall = scene.lo[:2] + wall * (scene.hi[:2] - scene.lo[:2])
    eta_wall = scene.eta_grad(np.concatenate([wall, np.zeros((len(wall), 1))], 1))[0]
    e0 = scene.eta0(P0)
    m1, m2 = min(1.0, eta_wall.min() / e0), min(1.0, eta_wall.max() / e0)
    v, wv = gl(n, 0.0, 1.0)  # mu = m1 (1 - v^2): L / eta0^2 -> 1 steeply as mu -> m1
    mus, w = [m1 * (1 - v ** 2)], [2 * m1 * v * wv]
    if m2 > m1:
        mu2, w2 = sqrt_both(max(8, n // 2), m1, m2)
        mus.append(mu2)
        w.append(w2)
    mus, w = np.concatenate(mus), np.concatenate(w)
    t, e = phi_lines(scene, P0, mus, h)
    trapped = 2 * 2 * math.pi * e0 ** 2 * (1 - m2)
    return float(2 * np.sum(w * t) + trapped), trapped, float(2 * np.sum(w * e))


def incident(scene, P0, n, h=None):
    """G at P0 with angular resolution n: (G, trapped part, stray trapped weight or, for the
    nested rule, its kept Kronrod error estimate, invariant error)."""
    P3 = np.zeros(3)
    P3[:len(P0)] = P0
    if not scene.lens:
        g, gt, e = incident_nested(scene, P3, n, h)
        return g, gt, e, 0.0
    D, W, trapped_w = quadrature(scene, P3, n)
    tau, trapped, err = trace(scene, P3, D, h)
    e2 = scene.eta0(P3) ** 2
    L = e2 * -np.expm1(-tau)  # 1 - exp(-inf) = 1: trapped rays give eta^2
    return float(np.sum(W * L) + e2 * trapped_w), e2 * trapped_w, float(np.sum(W[trapped])), err


LADDERS = {"lens": [24, 48, 96, 192, 384], "nested": [32, 64, 128, 256]}  # angular resolutions n, doubling


def point_task(args):
    name, P0 = args
    scene = SCENES[name]
    t0 = time.time()
    gs = []
    for n in LADDERS["lens" if scene.lens else "nested"]:
        g, gt, extra, err = incident(scene, P0, n)
        gs.append(g)
    # the larger of the last two changes on doubling (convergence can be erratic), plus,
    # for the adaptive rule, its kept Kronrod estimates, plus the RK4 step's bound
    error = max(abs(gs[-1] - gs[-2]), abs(gs[-2] - gs[-3])) + (0.0 if scene.lens else extra) + scene.step_rel * abs(gs[-1])
    return {"scene": name, "point": list(P0), "G": gs[-1], "G_error": error, "G_ladder": gs, "G_trapped": gt,
            "stray_trapped_weight": extra if scene.lens else 0.0, "invariant_error": err, "seconds": time.time() - t0}


# ---------------------------------------------------------------- self-test
def selftest():
    ok = True

    def check(what, value, tol):
        nonlocal ok
        good = abs(value) <= tol
        ok &= good
        print(f"  {'ok ' if good else 'BAD'} {what}: {value:.3e} (tol {tol:g})")

    print("uniform eta = 1, kappa = 1, unit square, centre: integrated rays against straight lines")
    uni = Smooth("uniform", 2, [0, 0], [1, 1], uniform_eta_grad, lambda r: np.ones(len(r)), "1", "1")
    exact = 16 * dblquad(lambda mu, ph: 1 - math.exp(-0.5 / (math.cos(ph) * math.sqrt(1 - mu * mu))),
                         0, math.pi / 4, 0, 1, epsabs=1e-13, epsrel=1e-13)[0]
    for n in (64, 256):
        D, W, _ = quadrature(uni, np.array([0.5, 0.5, 0.0]), n)
        tau, _, _ = trace(uni, np.array([0.5, 0.5, 0.0]), D)
        ell = uni.box_exit(np.broadcast_to([0.5, 0.5, 0.0], D.shape), D)
        short = ell < TAU_STOP
        check(f"n = {n}: max |tau - straight length| (tau < {TAU_STOP:g})", float(np.max(np.abs(tau - ell)[short])), 1e-10)
        check(f"n = {n}: tau = inf beyond", float(np.sum(np.isfinite(tau[~short]))), 0)
        g = float(np.sum(W * -np.expm1(-tau)))
        print(f"  n = {n}: G = {g:.10f}, dblquad of the straight-ray integral = {exact:.10f}")
        check(f"n = {n}: relative G difference (corner kinks: ~n^-2)", (g - exact) / exact, 1e-4 if n == 64 else 1e-5)

    print("Luneburg: rays entering parallel to +x at height y0 leave at the rim point (1, 0[, 0])")
    for name in ("lens_2d", "lens_3d"):
        sc = SCENES[name]
        y0 = np.linspace(-0.99, 0.99, 23)
        z0 = 0.3 * y0[::-1] if sc.dim == 3 else 0 * y0
        y0 = y0 * (0.9 if sc.dim == 3 else 1.0)
        r0 = np.stack([-np.sqrt(1 - y0 ** 2 - z0 ** 2), y0, z0], axis=1)
        d = np.tile([1.0, 0.0, 0.0], (len(y0), 1))
        r, p, _, st = integrate(sc, r0, d, np.zeros(len(y0)), t_max=2 * math.pi)
        check(f"{name}: max distance of the exit from (1, 0, 0)", float(np.max(np.linalg.norm(r - [1, 0, 0], axis=1))), 1e-9)
        check(f"{name}: max |exit direction + entry point|", float(np.max(np.linalg.norm(p + r0, axis=1))), 1e-9)
        check(f"{name}: max | |p| - eta |", invariant_error(sc, r, p), 1e-10)
    sc = SCENES["lens_2d"]
    P0, ph = np.array([0.0, 0.5, 0.0]), 0.3
    beta = (P0[1] * math.sin(ph)) ** 2
    mustar = math.sqrt(1 - (0.75 / (0.75 + beta)) / 1.75)
    D = dirs_2d(np.array([mustar - 1e-3, mustar + 1e-3]), np.array([ph, ph]))
    tau, trapped, _ = trace(sc, P0, D)
    print(f"  2D lens, (0, 0.5), phi = 0.3: mu* = {mustar:.6f}; mu* -+ 1e-3 trapped: {list(trapped)}")
    ok &= bool(not trapped[0] and trapped[1])

    print("linear eta = 1 + 0.5 y: in t = s / eta, x = t cos a and eta = cosh(t/2) + sin a sinh(t/2) (catenaries;")
    print("  the local radius of curvature eta / |grad eta| = 2 at a horizontal start, not circles)")
    lin = Smooth("linear", 2, [-1, -1], [1, 1], linear_eta_grad, lambda r: np.ones(len(r)), "1 + 0.5 * y", "1")
    a = np.linspace(-1.2, 1.2, 25)
    d = np.stack([np.cos(a), np.sin(a), 0 * a], axis=1)
    for tmax in (0.4, np.inf):
        r, p, _, st = integrate(lin, np.zeros((len(a), 3)), d, np.zeros(len(a)), t_max=tmax)
        t = r[:, 0] / np.cos(a)
        dist = 1 + 0.5 * r[:, 1] - (np.cosh(t / 2) + np.sin(a) * np.sinh(t / 2))
        check(f"max |eta - catenary| ({'t = 0.4' if tmax < 1 else 'at the wall'})", float(np.max(np.abs(dist))), 1e-10)
    check("max | |p| - eta |", invariant_error(lin, r, p), 1e-10)
    check("max distance of the exit from the wall", float(np.max(np.min(np.abs(np.abs(r[:, :2]) - 1), axis=1))), 1e-12)
    x = np.linspace(-0.05, 0.05, 11)  # horizontal start: y = 2 (cosh(x/2) - 1) ~ x^2 / (2 R), R = 2
    r, p, _, _ = integrate(lin, np.zeros((1, 3)), np.array([[1.0, 0, 0]]), np.zeros(1), t_max=0.05)
    check("horizontal start: 2 y / x^2 - 1 / R at x = 0.05", 2 * r[0, 1] / r[0, 0] ** 2 - 0.5, 2e-4)

    print("step halving (the same angular rule, n = 32 for lenses, 8 for the bump)")
    for name, P in (("bump_2d", (0.5, 0.5)), ("bump_2d", (0.1, 0.1)), ("lens_2d", (0.5, 0.0)), ("lens_2d", (1.2, 0.0)),
                    ("lens_3d", (1.0, 0.3, 0.0))):
        n = 32 if SCENES[name].lens else 8
        g1 = incident(SCENES[name], P, n)[0]
        g2 = incident(SCENES[name], P, n, SCENES[name].h / 2)[0]
        check(f"{name} {P}: G(h) - G(h/2) relative", (g1 - g2) / g2, 2e-7)
    print("self-test", "passed" if ok else "FAILED")
    return ok


def dumps(obj, indent=""):
    """JSON with each list on one line."""
    if isinstance(obj, dict):
        inner = indent + " "
        return "{\n" + ",\n".join(f"{inner}{json.dumps(k)}: {dumps(v, inner)}" for k, v in obj.items()) + "\n" + indent + "}"
    return json.dumps(obj)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--selftest", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument("--procs", type=int, default=2)
    args = ap.parse_args()
    if args.selftest:
        sys.exit(0 if selftest() else 1)
    tasks = [(name, P) for name in SCENES for P in POINTS[name]]
    tasks.sort(key=lambda t: t[0] != "bump_2d")  # the slowest first
    t0 = time.time()
    with Pool(args.procs) as pool:
        results = pool.map(point_task, tasks, chunksize=1)
    scenes = {}
    for name, sc in SCENES.items():
        rs = [r for r in results if r["scene"] == name]
        rs.sort(key=lambda r: POINTS[name].index(tuple(r["point"])))
        for r in rs:
            print(f"{name} {tuple(r['point'])}: G = {r['G']:.10f} +- {r['G_error']:.1e} (trapped part {r['G_trapped']:.6f}, "
                  f"stray trapped weight {r['stray_trapped_weight']:.1e}, | |p| - eta | {r['invariant_error']:.1e}, "
                  f"{r['seconds']:.0f} s) ladder {['%.9f' % g for g in r['G_ladder']]}")
        entry = {"eta": sc.eta_expr}
        if sc.eta_region:
            entry["eta_region"] = sc.eta_region
        entry.update({"kappa": sc.kappa_expr, "B": 1.0, "lower": sc.lo.tolist(), "upper": sc.hi.tolist(),
                      "walls": "cold (vacuum)", "points": [list(r["point"]) for r in rs],
                      "G": [r["G"] for r in rs], "G_error": [r["G_error"] for r in rs]})
        if sc.lens and sc.dim == 2:
            entry["G_trapped"] = [r["G_trapped"] for r in rs]
        scenes[name] = entry
    print(f"total {time.time() - t0:.0f} s")
    if args.out:
        out = {"source": "scripts/reference/curved_rays.py: backward curved-ray integration of L = eta^2 (1 - exp(-tau)), "
                         "RK4 in dt = ds/eta (step 0.01, cut exactly at the lens rim and walls, |p| = eta to 1e-11; closed-form "
                         "straight rays outside the lens), over angular rules split at the lens silhouette, the trapping "
                         "threshold and the corners (lenses: Gauss-Legendre x Gauss/trapezoid, n up to 384; bump: Gauss-Legendre "
                         "in w_z x adaptive Gauss-Kronrod in phi, n up to 256); G_error = the larger of the last two changes "
                         "on doubling n, plus the step-halving bound (1e-9 of G; bump 2e-7)",
               "definition": "G = Int over the unit sphere of L dw, B = 1, cold walls; 2D scenes are z-invariant with 3D rays "
                             "(eta w_z conserved, a ray leaves when (x, y) leaves the square). G_trapped: the part of G from "
                             "rays that never leave a 2D lens (steep ones: with eta w_z conserved, the in-plane orbit, an "
                             "ellipse about the axis, stays inside rho < 1); L = eta^2 there because tau is infinite for any "
                             "kappa > 0. In lens_2d kappa is ~1e-68 to 1e-3 on those orbits, so a "
                             "solver reaches that only at infinite path length: compare G - G_trapped there as well",
               "scenes": scenes}
        with open(args.out, "w") as f:
            f.write(dumps(out) + "\n")


if __name__ == "__main__":
    main()
