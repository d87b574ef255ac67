#!/usr/bin/python3
"""Reference profile of the incident radiation G along the focal column of the Luneburg
lens deck (examples/benchmarks/luneburg_lens.toml), for the discrete beam the deck
defines, by forward ray tracing independent of the solver's grid and angular transport.

Scene: eta^2 = 1 + s (1 - rho^2) in rho < 1 (s = 1: the Luneburg lens, eta = 1 outside,
continuous at the rim), no absorption, box [-1.5, 1.5]^2, a beam of flux F = 1 entering
through xmin on the window y in [-0.4, 0.4]. The deck's beam is not the direction (1, 0, 0)
itself: BoundaryConditions gives it to the two ordinates of the polar level nearest it
that bracket it in azimuth, phi = +-pi / n_phi, with equal shares (net flux along x), and
to their mirror images across z, w_z = +-mu_1 (mu_1 the smallest positive Gauss node of
n_mu). So four pencils, each carrying flux F / 4 through the face per unit y.

Rays: p = eta dr/ds, dt = ds / eta: dr/dt = p, dp/dt = eta grad eta = grad(eta^2 / 2), so
p_z = eta w_z = mu_1 is conserved and the in-plane motion is that of a 2D ray of index
sqrt(eta^2 - mu_1^2) (here dp/dt = -s r inside, straight outside). The ±w_z images share
their in-plane path, so two families (phi = +-pi/n_phi) of in-plane rays, each with flux
F / 2 per unit entry height. Inside the lens the ray equation is integrated by RK4 in t
(fixed step h, the exit step cut at the rim by bisection on the step length, so the kink
of grad eta at the rim never lies inside a step); outside, straight lines, closed form.

What G is here: the pencils have no spread in angle, so G = |F_xy| / |w_xy| along each ray
tube, and |F_xy| w_perp = dP is conserved (no absorption): the integral of G over a
region is sum over ray tubes of dP x (3D path length in the region), dP = (F / 2) dy0. The
S_N cell value approximates G's cell average, so the reference is the cell average of G
over the cells of the focal column (track-length estimate: entry heights on a fine
midpoint rule, path lengths clipped exactly to the cells). The S_N beam lights the face
cells whose centres lie in the window; the resolutions used here put its ends on cell
edges, so the lit width is the window's. Also written: G averaged over y on the column's
centre line (crossing density), each family's focus (the x of least RMS spread of its exit
rays: they meet at r = p0 at t = pi/2, |r| = sqrt(1 - w_z^2), inside the rim), and for the
upper half of the beam (window [0, 0.4], the same rays for y0 > 0) its centroid on the
columns centred in [0.75, 1.25] and the zero of the line through them: its rays cross the
axis at the focus, so that crossing measures the focal length, for s = 1 and for the
lenses s = 0.8, 1.25.

Accuracy: doubling the rays and halving h move the cell averages by < 1e-8 and the axis
crossing by < 1e-6 (printed). Self-test (--selftest): RK4 exits against the closed-form
orbits r = r0 cos(wt) + p0 sin(wt) / w, w = sqrt(s); no lens gives G = 1 / w_x in the
beam; on a thin column the track-length cell average and the crossing density agree
(5e-5); the flux through a column beyond the lens is the beam's.
Run time: about 5 minutes on 2 cores (most of it the column scans inside the lens).

Usage: luneburg_profile.py [--selftest] [--out FILE]
"""
import argparse
import datetime
import json
import math
import sys

import numpy as np
from numpy.polynomial.legendre import leggauss

BOX = 1.5
WINDOW = (-0.4, 0.4)
FLUX = 1.0


def beam_ordinates(n_mu, n_phi):
    """w_z = mu_1 (smallest positive Gauss node) and the azimuths +-pi / n_phi."""
    nodes = leggauss(n_mu)[0]
    return float(np.min(nodes[nodes > 0])), math.pi / n_phi


# ---------------------------------------------------------------- rays
def rk4(r, p, h, s):
    """One RK4 step of dr/dt = p, dp/dt = -s r (h a scalar or one per ray)."""
    h = np.asarray(h, float)
    hv = h[:, None] if h.ndim else h
    k1r, k1p = p, -s * r
    k2r, k2p = p + 0.5 * hv * k1p, -s * (r + 0.5 * hv * k1r)
    k3r, k3p = p + 0.5 * hv * k2p, -s * (r + 0.5 * hv * k2r)
    k4r, k4p = p + hv * k3p, -s * (r + hv * k3r)
    return r + hv / 6 * (k1r + 2 * k2r + 2 * k3r + k4r), p + hv / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)


def circle_entry(P, D):
    """Distance along unit D from P (outside) to the unit circle, nan where it misses."""
    b = np.sum(P * D, axis=1)
    c = np.sum(P * P, axis=1) - 1.0
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        lam = -b - np.sqrt(disc)
    return np.where((disc > 0) & (lam > 0), lam, np.nan)


def trace_family(y0, phi, wz, s, h):
    """In-plane rays entering at (-BOX, y0) along (cos phi, sin phi), in-plane index
    sqrt(eta^2 - wz^2). Returns the entry and exit points on the rim, the unit in-plane
    exit directions, and the chords of the RK4 steps inside the lens (segs: start, end,
    3D length per in-plane length)."""
    n = len(y0)
    P = np.stack([np.full(n, -BOX), y0], axis=1)
    D = np.tile([math.cos(phi), math.sin(phi)], (n, 1))
    lam = circle_entry(P, D)
    if np.any(np.isnan(lam)):
        raise ValueError("a beam ray misses the lens")
    entry = P + lam[:, None] * D
    pin = math.sqrt(1.0 - wz * wz)  # |p_xy| = sqrt(eta^2 - wz^2), eta = 1 at the rim
    r, p = entry.copy(), pin * D
    idx = np.arange(n)
    exit_r, exit_p = np.zeros((n, 2)), np.zeros((n, 2))
    segments = []  # (start, end, eta^2 at the midpoint)
    tmax = 1.25 * math.pi / math.sqrt(s) if s > 0 else 0.0
    t = 0.0
    while len(idx):
        r1, p1 = rk4(r, p, h, s)
        out = np.sum(r1 * r1, axis=1) >= 1.0
        if t > tmax:
            raise RuntimeError("a ray stays in the lens")
        if out.any():  # bisect the step length to the rim
            lo, hi = np.zeros(out.sum()), np.full(out.sum(), h)
            ro, po = r[out], p[out]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                rm, _ = rk4(ro, po, mid, s)
                inside = np.sum(rm * rm, axis=1) < 1.0
                lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
            re, pe = rk4(ro, po, hi, s)
            re /= np.linalg.norm(re, axis=1)[:, None]  # on the rim to round-off
            exit_r[idx[out]], exit_p[idx[out]] = re, pe
            segments.append((ro, re))
        keep = ~out
        segments.append((r[keep], r1[keep]))
        idx, r, p = idx[keep], r1[keep], p1[keep]
        t += h
    exit_d = exit_p / np.linalg.norm(exit_p, axis=1)[:, None]
    # the 3D length of an in-plane chord: ds / dl = eta / sqrt(eta^2 - wz^2)
    segs = []
    for a, b in segments:
        m = 0.5 * (a + b)
        e2 = 1.0 + s * (1.0 - np.sum(m * m, axis=1))
        segs.append((a, b, np.sqrt(e2 / (e2 - wz * wz))))
    return dict(P=P, D=D, entry=entry, exit_r=exit_r, exit_d=exit_d, segs=segs, pin=pin)


def straight_segments(fam, wz):
    """The straight pieces: from the face to the rim, and from the rim to the box edge."""
    P, D, entry, er, ed = fam["P"], fam["D"], fam["entry"], fam["exit_r"], fam["exit_d"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ell = np.min(np.stack([np.where(ed[:, 0] > 0, (BOX - er[:, 0]) / ed[:, 0], np.inf),
                               np.where(ed[:, 1] > 0, (BOX - er[:, 1]) / ed[:, 1],
                                        np.where(ed[:, 1] < 0, (-BOX - er[:, 1]) / ed[:, 1], np.inf))]), axis=0)
    f = 1.0 / math.sqrt(1.0 - wz * wz)
    n = len(P)
    return [(P, entry, np.full(n, f)), (er, er + ell[:, None] * ed, np.full(n, f))]


def deposit(segs, weight, xa, xb, edges):
    """sum over segments of weight x 3D length in each cell [xa, xb] x [edges[k], edges[k+1]]."""
    out = np.zeros(len(edges) - 1)
    for a, b, f in segs:
        d = b - a
        u0, u1 = np.zeros(len(a)), np.ones(len(a))
        with np.errstate(divide="ignore", invalid="ignore"):
            ua, ub = (xa - a[:, 0]) / d[:, 0], (xb - a[:, 0]) / d[:, 0]
        moving = d[:, 0] != 0
        lo = np.where(moving, np.minimum(ua, ub), np.where((a[:, 0] >= xa) & (a[:, 0] <= xb), 0.0, 2.0))
        hi = np.where(moving, np.maximum(ua, ub), np.where((a[:, 0] >= xa) & (a[:, 0] <= xb), 1.0, -1.0))
        u0, u1 = np.maximum(u0, lo), np.minimum(u1, hi)
        sel = u1 > u0
        if not sel.any():
            continue
        a, d, f, u0, u1 = a[sel], d[sel], f[sel], u0[sel], u1[sel]
        length = np.linalg.norm(d, axis=1) * (u1 - u0) * f * weight
        ya, yb = a[:, 1] + u0 * d[:, 1], a[:, 1] + u1 * d[:, 1]
        ylo, yhi = np.minimum(ya, yb), np.maximum(ya, yb)
        span = yhi - ylo
        k0 = max(0, int(np.searchsorted(edges, ylo.min(), side="right")) - 1)
        k1 = min(len(edges) - 1, int(np.searchsorted(edges, yhi.max(), side="left")))
        for k in range(k0, k1):
            ov = np.clip(np.minimum(yhi, edges[k + 1]) - np.maximum(ylo, edges[k]), 0.0, None)
            flat = span <= 1e-14
            frac = np.where(flat, ((ylo >= edges[k]) & (ylo < edges[k + 1])).astype(float),
                            ov / np.where(flat, 1.0, span))
            out[k] += np.sum(length * frac)
    return out


def line_crossings(fam, x, wz):
    """y and |w_x| where each ray crosses the vertical line x (first crossing), nan where none."""
    er, ed = fam["exit_r"], fam["exit_d"]
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (x - er[:, 0]) / ed[:, 0]
    y = er[:, 1] + lam * ed[:, 1]
    ok = (lam >= 0) & (ed[:, 0] > 0) & (np.abs(y) <= BOX)
    wx = ed[:, 0] * math.sqrt(1.0 - wz * wz)
    return np.where(ok, y, np.nan), wx


def focus(fam, s):
    """Where a family's rays meet: inside the lens every ray of it is at r = p0 / sqrt(s) at
    t = pi / (2 sqrt(s)) (r = r0 cos(wt) + p0 sin(wt) / w), if that point is inside the rim;
    otherwise the point of least RMS spread in y of the straight exit rays. Returns x, y and
    that spread (0: the exact meeting point)."""
    p0 = fam["pin"] * fam["D"][0]
    if s > 0 and float(np.dot(p0, p0)) < s:
        return float(p0[0] / math.sqrt(s)), float(p0[1] / math.sqrt(s)), 0.0
    er, ed = fam["exit_r"], fam["exit_d"]
    slope = ed[:, 1] / ed[:, 0]
    y0 = er[:, 1] - slope * er[:, 0]  # y = y0 + slope x
    A, B = y0 - y0.mean(), slope - slope.mean()
    xf = -np.mean(A * B) / np.mean(B * B)
    spread = math.sqrt(np.mean((A + B * xf) ** 2))
    return float(xf), float(np.mean(y0 + slope * xf)), spread


def trace_beam(n_mu, n_phi, s=1.0, rays=40000, h=0.005, window=WINDOW):
    """The deck's discrete beam: both azimuth families, each with its flux per ray."""
    wz, phi0 = beam_ordinates(n_mu, n_phi)
    w0, w1 = window
    y0 = w0 + (w1 - w0) * (np.arange(rays) + 0.5) / rays
    weight = 0.5 * FLUX * (w1 - w0) / rays  # F / 2 per family per unit height
    fams = []
    for phi in (phi0, -phi0):
        fam = trace_family(y0, phi, wz, s, h)
        fam["all_segs"] = fam["segs"] + straight_segments(fam, wz)
        fams.append(fam)
    return dict(wz=wz, phi=phi0, weight=weight, fams=fams, foci=[focus(f, s) for f in fams])


def profile(beam, cells, column):
    """Cell-averaged G on the column of cells [column[0], column[1]] x (the grid's rows), and
    beyond the rim the average over each row of G on the column's centre line."""
    dy = 2 * BOX / cells
    edges = -BOX + dy * np.arange(cells + 1)
    xa, xb = column
    xc = 0.5 * (xa + xb)
    cell_int = np.zeros(cells)
    line = np.zeros(cells)
    for fam in beam["fams"]:
        cell_int += deposit(fam["all_segs"], beam["weight"], xa, xb, edges)
        if xc >= 1.0:
            y, wx = line_crossings(fam, xc, beam["wz"])
            ok = ~np.isnan(y)
            k = np.clip(np.floor((y[ok] + BOX) / dy).astype(int), 0, cells - 1)
            np.add.at(line, k, beam["weight"] / wx[ok] / dy)
    return dict(y=edges[:-1] + 0.5 * dy, G=cell_int / ((xb - xa) * dy), G_line=line if xc >= 1.0 else None)


def stats(y, G):
    """Peak y, centroid, RMS width, half width at half maximum (cells above half the peak,
    contiguous around it, x cell height / 2, as tests/regression/refraction_test.cpp), and
    the integral."""
    G = np.asarray(G, float)
    y = np.asarray(y, float)
    dy = y[1] - y[0]
    top = int(np.argmax(G))
    total = float(np.sum(G))
    c = float(np.sum(G * y) / total)
    rms = float(math.sqrt(np.sum(G * (y - c) ** 2) / total))
    lo = hi = top
    while lo > 0 and G[lo - 1] > 0.5 * G[top]:
        lo -= 1
    while hi + 1 < len(G) and G[hi + 1] > 0.5 * G[top]:
        hi += 1
    return dict(peak_y=float(y[top]), peak_G=float(G[top]), centroid=c, rms_width=rms,
                half_width=0.5 * (hi - lo + 1) * dy, integral=total * dy)


# ---------------------------------------------------------------- self-test
def selftest():
    ok = True

    def check(what, value, tol):
        nonlocal ok
        good = abs(value) <= tol
        ok &= bool(good)
        print(f"  {'ok ' if good else 'BAD'} {what}: {value:.3e} (tol {tol:g})")

    y0 = np.linspace(-0.39, 0.39, 41)
    for s, wz, phi in ((1.0, 0.0, 0.0), (1.0, 0.1834, 0.0982), (0.7, 0.3, -0.2)):
        fam = trace_family(y0, phi, wz, s, 0.005)
        # closed form: r = r0 cos(w t) + p0 sin(w t) / w; the exit is the first t > 0 with |r| = 1
        r0, p0 = fam["entry"], fam["pin"] * fam["D"]
        w = math.sqrt(s)
        a, b, c = np.sum(r0 * r0, 1), np.sum(p0 * p0, 1) / s, np.sum(r0 * p0, 1) / w
        # |r|^2 = a cos^2 + b sin^2 + 2 c sin cos = 1 with a = 1: (b - 1) sin + 2 c cos = 0
        tt = np.arctan2(-2 * c, b - 1) / w
        tt = np.where(tt <= 0, tt + math.pi / w, tt)
        rx = r0 * np.cos(w * tt)[:, None] + p0 * (np.sin(w * tt) / w)[:, None]
        check(f"s = {s}, w_z = {wz}, phi = {phi}: max |RK4 exit - closed-form orbit's|",
              float(np.max(np.linalg.norm(fam["exit_r"] - rx, axis=1))), 1e-9)
        steps = 2000  # every ray of the family at r = p0 / w at t = pi / (2 w)
        r, p = r0.copy(), p0.copy()
        for _ in range(steps):
            r, p = rk4(r, p, 0.5 * math.pi / w / steps, s)
        check(f"  the same rays at t = pi / (2 w): max |r - p0 / w|", float(np.max(np.linalg.norm(r - p0 / w, axis=1))),
              1e-9)
        if wz == 0.0 and phi == 0.0:
            check("Luneburg, w_z = 0: max distance of the exit from (1, 0)",
                  float(np.max(np.linalg.norm(fam["exit_r"] - [1.0, 0.0], axis=1))), 1e-9)
    # no lens (s -> 0: eta = 1 to round-off): G = 1 / w_x in the beam, before and after x = 0
    wz, phi = beam_ordinates(8, 32)
    flat = trace_beam(8, 32, s=1e-30, rays=4000, h=0.05)
    wx = math.sqrt(1 - wz * wz) * math.cos(phi)
    for column, lit in (((-1.1, -1.05), 0.3), ((1.2, 1.25), 0.1)):  # both families' strips overlap on |y| < lit
        pr = profile(flat, 60, column)
        inner = np.abs(pr["y"]) < lit
        check(f"no lens, column x in {column}: max |G - 1 / w_x| inside the beam",
              float(np.max(np.abs(pr["G"][inner] - 1 / wx))), 1e-9)
    # two estimators of the lens's G beyond the rim: the cell average over a thin column
    # (path lengths) and the centre line's crossing density, averaged over each row
    lens = trace_beam(8, 32, rays=40000)
    pr = profile(lens, 60, (1.2, 1.2001))
    lit = pr["G_line"] > 0.05 * pr["G_line"].max()
    check("thin column at x = 1.2: max relative |cell average - centre-line average| where lit",
          float(np.max(np.abs(pr["G"][lit] / pr["G_line"][lit] - 1))), 2e-3)
    # power: the column's G times w_x, summed, is the beam's flux (every ray leaves through xmax)
    y, wxc = line_crossings(lens["fams"][0], 1.2, wz)
    y2, wxc2 = line_crossings(lens["fams"][1], 1.2, wz)
    flux = lens["weight"] * (np.sum(~np.isnan(y)) + np.sum(~np.isnan(y2)))
    check("flux through x = 1.2 / flux in - 1", flux / (FLUX * (WINDOW[1] - WINDOW[0])) - 1, 1e-12)
    print("self-test", "passed" if ok else "FAILED")
    return ok


# ---------------------------------------------------------------- main
# The resolutions (cells per side, n_mu, n_phi): 60 and 8 x 32 are the deck's own and the
# ctest's (tests/regression/check_luneburg_profile.py); 120 and 8 x 64 for comparison.
# Their lit window ends lie on cell edges (0.4 = 1.5 - 22 x 0.05 = 1.5 - 44 x 0.025).
CASES = [("60_8x32", 60, 8, 32), ("120_8x64", 120, 8, 64)]
HALF_WINDOW = (0.0, 0.4)  # the upper half of the deck's beam: its centroid crosses the axis at the focus
FIT = (0.75, 1.25)  # columns whose centres lie here give the half beam's centroid line
LENS_VARIANTS = [0.8, 1.25]  # eta^2 = 1 + s (1 - rho^2): the half beam's axis crossing for s != 1


def dumps(obj, indent=""):
    if isinstance(obj, dict):
        inner = indent + " "
        return "{\n" + ",\n".join(f"{inner}{json.dumps(k)}: {dumps(v, inner)}" for k, v in obj.items()) + "\n" + indent + "}"
    return json.dumps(obj)


def rounded(a, digits=6):
    return [round(float(v), digits) for v in a]


def centroid_line(beam, cells):
    """The half beam's centroid on each column with its centre in FIT, and the line through
    them: its zero (the axis crossing: the focus) and slope."""
    dy = 2 * BOX / cells
    xc = -BOX + dy * (np.arange(cells) + 0.5)
    cols = [i for i in range(cells) if FIT[0] <= xc[i] <= FIT[1]]
    cen = [stats(*[profile(beam, cells, (xc[i] - 0.5 * dy, xc[i] + 0.5 * dy))[k] for k in ("y", "G")])["centroid"]
           for i in cols]
    slope, icpt = np.polyfit(xc[cols], cen, 1)
    return [float(xc[i]) for i in cols], cen, float(-icpt / slope), float(slope)


def case(cells, n_mu, n_phi, rays, h):
    dy = 2 * BOX / cells
    focal = (1.0, 1.0 + dy)  # the column the test measures: the cell that x = 1 locates
    full = trace_beam(n_mu, n_phi, rays=rays, h=h)
    half = trace_beam(n_mu, n_phi, rays=rays, h=h, window=HALF_WINDOW)
    full_p, half_p = profile(full, cells, focal), profile(half, cells, focal)
    xs, cen, cross, slope = centroid_line(half, cells)
    # convergence: twice the rays, half the step
    full2 = trace_beam(n_mu, n_phi, rays=2 * rays, h=0.5 * h)
    half2 = trace_beam(n_mu, n_phi, rays=2 * rays, h=0.5 * h, window=HALF_WINDOW)
    change = max(float(np.max(np.abs(profile(full2, cells, focal)["G"] - full_p["G"]))),
                 float(np.max(np.abs(profile(half2, cells, focal)["G"] - half_p["G"]))))
    cross_change = abs(centroid_line(half2, cells)[2] - cross)
    scan = {}
    for i in range(cells):
        xa = -BOX + i * dy
        if xa + 0.5 * dy >= 0.0:
            scan[f"{xa + 0.5 * dy:.4f}"] = {k: round(v, 6) for k, v in stats(*[profile(full, cells, (xa, xa + dy))[k]
                                                                                for k in ("y", "G")]).items()}
    return dict(full=full, full_p=full_p, half_p=half_p, xs=xs, cen=cen, cross=cross, slope=slope, change=change,
                cross_change=cross_change, scan=scan, focal=focal)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--selftest", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument("--rays", type=int, default=40000)
    ap.add_argument("--h", type=float, default=0.005)
    args = ap.parse_args()
    if args.selftest:
        sys.exit(0 if selftest() else 1)
    cases = {}
    for name, cells, n_mu, n_phi in CASES:
        c = case(cells, n_mu, n_phi, args.rays, args.h)
        fst, hst = stats(c["full_p"]["y"], c["full_p"]["G"]), stats(c["half_p"]["y"], c["half_p"]["G"])
        lst = stats(c["full_p"]["y"], c["full_p"]["G_line"])
        b = c["full"]
        print(f"{name}: {cells} x {cells} cells, {n_mu} x {n_phi} ordinates: beam w_z +-{b['wz']:.6f}, phi +-{b['phi']:.6f}; "
              f"focal column x in [{c['focal'][0]:.4f}, {c['focal'][1]:.4f}]")
        print("  family foci (x, y; RMS spread of the exit rays there, 0: exact): " +
              ", ".join(f"({x:.4f}, {y:+.4f}; {sp:.1e})" for x, y, sp in b["foci"]))
        print("  full beam, cell averages: " + ", ".join(f"{k} {v:.4f}" for k, v in fst.items()))
        print("  full beam, centre line:   " + ", ".join(f"{k} {v:.4f}" for k, v in lst.items()))
        print("  half beam, cell averages: " + ", ".join(f"{k} {v:.4f}" for k, v in hst.items()))
        print(f"  half beam centroid line over columns {c['xs'][0]:.4f}..{c['xs'][-1]:.4f}: axis crossing x = "
              f"{c['cross']:.4f}, slope {c['slope']:.4f}")
        print(f"  2x rays, h/2: G on the focal column moves {c['change']:.1e}, the crossing {c['cross_change']:.1e}")
        band = np.abs(c["full_p"]["y"]) < 0.3
        print("  y:     ", " ".join(f"{v:+6.3f}" for v in c["full_p"]["y"][band]))
        print("  G full:", " ".join(f"{v:6.3f}" for v in c["full_p"]["G"][band]))
        print("  G half:", " ".join(f"{v:6.3f}" for v in c["half_p"]["G"][band]))
        cases[name] = {
            "cells": [cells, cells], "n_mu": n_mu, "n_phi": n_phi, "beam_w_z": b["wz"], "beam_phi": b["phi"],
            "focal_column_x": list(c["focal"]), "y": rounded(c["full_p"]["y"], 10),
            "full_beam": {"G": rounded(c["full_p"]["G"]), "stats": {k: round(v, 6) for k, v in fst.items()},
                          "G_centre_line": rounded(c["full_p"]["G_line"]),
                          "stats_centre_line": {k: round(v, 6) for k, v in lst.items()}},
            "half_beam": {"window": list(HALF_WINDOW), "G": rounded(c["half_p"]["G"]),
                          "stats": {k: round(v, 6) for k, v in hst.items()},
                          "centroid_columns_x": rounded(c["xs"], 10), "centroids": rounded(c["cen"]),
                          "axis_crossing_x": round(c["cross"], 6), "centroid_slope": round(c["slope"], 6)},
            "family_foci": [{"x": round(x, 6), "y": round(y, 6)} for x, y, _ in b["foci"]],
            "G_change_2x_rays_half_step": c["change"], "crossing_change_2x_rays_half_step": c["cross_change"],
            "full_beam_column_scan": c["scan"]}
    variants = {}
    for s in LENS_VARIANTS:
        cells, n_mu, n_phi = CASES[0][1:]
        half = trace_beam(n_mu, n_phi, s=s, rays=args.rays, h=args.h, window=HALF_WINDOW)
        xs, cen, cross, slope = centroid_line(half, cells)
        foci = trace_beam(n_mu, n_phi, s=s, rays=args.rays, h=args.h)["foci"]
        print(f"lens eta^2 = 1 + {s} (1 - rho^2), {CASES[0][0]}: half beam axis crossing x = {cross:.4f} (slope {slope:.4f}); "
              f"family foci x = {foci[0][0]:.4f}")
        variants[f"{s}"] = {"axis_crossing_x": round(cross, 6), "centroid_slope": round(slope, 6),
                            "family_focus_x": round(foci[0][0], 6)}
    if args.out:
        out = {"source": "scripts/reference/luneburg_profile.py: forward ray tracing of the deck's discrete beam (its four "
                         "ordinates: w_z = +-mu_1, phi = +-pi/n_phi, equal shares) through eta^2 = 2 - rho^2 with the ray "
                         f"equation (RK4 in dt = ds/eta, step {args.h:g}, the exit step cut at the rim by bisection; straight "
                         "rays outside); G's cell averages from the rays' 3D path lengths in each cell (track length; "
                         f"dP = F/2 dy0 per azimuth family, {args.rays} entry heights on a midpoint rule per family); "
                         "no absorption",
               "generated": datetime.date.today().isoformat(),
               "deck": "examples/benchmarks/luneburg_lens.toml",
               "definition": "G = the S_N cell value's continuum counterpart: the average of the beam's incident radiation "
                             "over each cell [focal_column_x] x [y - dy/2, y + dy/2]. full_beam: the deck's beam (window "
                             "y in [-0.4, 0.4] at x = -1.5, flux 1 along x); half_beam: its upper half (window [0, 0.4], "
                             "the same rays for y0 > 0), whose centroid crosses the axis at the focus: centroids on the "
                             "columns centred in [0.75, 1.25], the line fitted through them, its zero axis_crossing_x. "
                             "stats: peak_y (cell of the maximum), peak_G, centroid and RMS width of the column's G, "
                             "half_width at half maximum (contiguous cells above half the peak x dy / 2), integral "
                             "(sum G dy). family_foci: where each azimuth family's rays meet (s = 1: all of them at r = p0 "
                             "at t = pi/2, |r| = sqrt(1 - w_z^2) < 1, inside the rim). lens_variants: eta^2 = 1 + s "
                             "(1 - rho^2), 60 cells, 8 x 32 (family_focus_x: the meeting point if inside the lens, "
                             "else the least RMS spread of the exit rays)",
               "cases": cases, "lens_variants": variants}
        with open(args.out, "w") as f:
            f.write(dumps(out) + "\n")


if __name__ == "__main__":
    main()
