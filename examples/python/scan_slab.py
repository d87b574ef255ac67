#!/usr/bin/python3
"""Reflection and transmission of a slab against its optical thickness, from Python.

A slab of unit extinction and thickness tau, lit by isotropic radiance L = 1 on its left
face, for three single-scattering albedos. Each run is a dict deck; R and T are the
slab's outflows through its two faces over the inflow (summary["balance"]), A its
absorption. It checks what must hold: R + T + A = 1 (the run's balance) and, without
scattering, T against the quadrature's own transmittance sum w mu exp(-tau/mu) / sum w mu
(Gauss-Legendre, 16 nodes: to the spatial error of 400 diamond cells) and the exact diffuse
transmittance 2 E3(tau) (to the quadrature's error, 0.3 % at tau = 0.1).
Writes slab_scan.csv and slab_scan.png into --out.

Run: PYTHONPATH=build/python /usr/bin/python3 examples/python/scan_slab.py --out runs/scan
"""
import argparse
import os

import numpy
import scipy.special

import ordinate

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="runs/slab_scan", help="directory for the table and plot")
parser.add_argument("--threads", type=int, default=None)
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)


def slab(tau, albedo):
    return {
        "problem": {"name": "slab_scan"},
        "grid": {"cells": [400], "lower": [0.0], "upper": [tau]},
        "angles": {"n_mu": 16, "n_phi": 4, "polar_axis": "x"},
        "boundary": {"xmin": {"isotropic": 1.0}},
        "region": [{"sigma_a": 1.0 - albedo, "sigma_s": albedo}],
        "solver": {"tolerance": 1e-10, "scheme": "diamond"},
        "output": {"vtk": False},
    }


nodes, weights = numpy.polynomial.legendre.leggauss(16)
mu, w = nodes[nodes > 0], weights[nodes > 0]
taus = numpy.logspace(-1, 1, 9)
albedos = [0.0, 0.9, 1.0]
rows = []
for albedo in albedos:
    for tau in taus:
        with ordinate.run(slab(tau, albedo), threads=args.threads) as result:
            assert result.converged, result.message
            b = result.summary["balance"]
            incoming = b["inflow"]["xmin"]
            R, T = b["outflow"]["xmin"] / incoming, b["outflow"]["xmax"] / incoming
            A = b["absorption"] / incoming
        assert abs(R + T + A - 1.0) < 1e-8, f"tau {tau}, albedo {albedo}: R + T + A = {R + T + A}"
        if albedo == 0.0:
            exact = 2.0 * scipy.special.expn(3, tau)
            discrete = numpy.sum(w * mu * numpy.exp(-tau / mu)) / numpy.sum(w * mu)
            assert R < 1e-12, (tau, R)
            assert abs(T - discrete) < 2e-3 * discrete, (tau, T, discrete)
            assert abs(T - exact) < 5e-3 * exact, (tau, T, exact)
        rows.append((albedo, tau, R, T, A))
        print(f"albedo {albedo:.1f}  tau {tau:7.3f}  R {R:.6f}  T {T:.6f}  A {A:.6f}")

table = numpy.array(rows)
numpy.savetxt(os.path.join(args.out, "slab_scan.csv"), table, delimiter=",",
              header="albedo,tau,R,T,A", comments="")
# Transmission falls with thickness; a scattering slab reflects more as it thickens.
for albedo in albedos:
    part = table[table[:, 0] == albedo]
    assert numpy.all(numpy.diff(part[:, 3]) < 0), f"T not falling with tau at albedo {albedo}"
    if albedo > 0:
        assert numpy.all(numpy.diff(part[:, 2]) > 0), f"R not rising with tau at albedo {albedo}"

import matplotlib  # noqa: E402  (only for the picture)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

figure, axes = plt.subplots(figsize=(6, 4))
for albedo, colour in zip(albedos, ["C0", "C1", "C2"]):
    part = table[table[:, 0] == albedo]
    axes.semilogx(part[:, 1], part[:, 2], "o--", color=colour, label=f"R, albedo {albedo}")
    axes.semilogx(part[:, 1], part[:, 3], "s-", color=colour, label=f"T, albedo {albedo}")
fine = numpy.logspace(-1, 1, 200)
axes.semilogx(fine, 2 * scipy.special.expn(3, fine), "k:", lw=1, label="2 E3(tau), exact T (no scattering)")
axes.set_xlabel("optical thickness tau")
axes.set_ylabel("fraction of the incident flux")
axes.legend(fontsize=7)
figure.tight_layout()
figure.savefig(os.path.join(args.out, "slab_scan.png"), dpi=120)
print(f"wrote {args.out}/slab_scan.csv and slab_scan.png")
