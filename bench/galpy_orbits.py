#!/usr/bin/env python3
"""galpy doing the work of `barflow bench orbits` (200 orbits x 10 bar periods, Model S).

Model S of Englmaier & Gerhard (data/models/S.toml) in galpy:
  bulge  modified Hubble, rho0 = 23.6 Msun/pc^3, r_b = 0.33 kpc -> interpSphericalPotential (C)
         built from the exact enclosed mass (galpy has no modified Hubble profile);
  disc   Kuzmin-Toomre, M = 2.3e11 Msun, a = 14.1 kpc              -> KuzminDiskPotential (C);
  bar    Ferrers n = 1, rho0 = 0.2238 Msun/pc^3, a = 5, b = c = 2 kpc,
         Omega_p = 32 km/s/kpc                                       -> FerrersPotential (pure Python).

Initial conditions as barflow's bench_initial_conditions: x = 0.5 ... 5 kpc on the major axis,
bar-frame v_y = v_c(x) - Omega_p x with v_c of the m = 0 force (bar monopole included), i.e.
inertial v_T = v_c(x). Tolerance rtol = atol = 1e-12 as barflow's DEFAULT_TOL, DOP853 in both.

(a) the full barred model: galpy must use its Python DOP853 because FerrersPotential has no C
    implementation. That is so slow that we time N_FERRERS orbits for PERIODS_FERRERS bar periods
    and scale linearly to 200 x 10 (stated in the output).
(b) bulge + disc only (all C, dop853_c, one core): an upper bound on galpy's speed for this work.
(c) the cost of one FerrersPotential force evaluation (Rforce + phitorque at a fresh point).

Prints one JSON object. Run through bench/galpy_orbits.sh, which makes the venv.
"""
import json
import math
import os
import sys
import time
import warnings

import numpy as np
from galpy.orbit import Orbit
from galpy.potential import FerrersPotential, KuzminDiskPotential, interpSphericalPotential, vcirc

G = 4.300917270e-6  # kpc (km/s)^2 / Msun
RO, VO = 8.0, 220.0  # galpy's natural units: kpc, km/s
MSUN_PER_KPC3 = 1e9  # per Msun/pc^3

N_ORBITS, PERIODS = 200, 10.0
N_FERRERS = int(os.environ.get("N_FERRERS", "2"))
PERIODS_FERRERS = float(os.environ.get("PERIODS_FERRERS", "1"))
OMEGA_P = 32.0  # km/s/kpc


def bulge_mass(r):
    rho0, rb = 23.6 * MSUN_PER_KPC3, 0.33
    s = r / rb
    return 4 * math.pi * rho0 * rb**3 * (math.asinh(s) - s / math.sqrt(1 + s * s))


def bulge_phi(r):
    rho0, rb = 23.6 * MSUN_PER_KPC3, 0.33
    return -4 * math.pi * G * rho0 * rb**3 * math.asinh(r / rb) / r


def make_potentials():
    rgrid = np.geomspace(1e-4, 80.0, 4001) / RO
    bulge = interpSphericalPotential(
        rforce=lambda r: -G * bulge_mass(r * RO) / (r * RO) ** 2 * RO / VO**2,
        rgrid=rgrid,
        Phi0=bulge_phi(rgrid[0] * RO) / VO**2,
        ro=RO,
        vo=VO,
    )
    disc = KuzminDiskPotential(amp=G * 2.3e11 / (VO**2 * RO), a=14.1 / RO, ro=RO, vo=VO)
    a, b, c = 5.0, 2.0, 2.0
    rho0 = 0.2238 * MSUN_PER_KPC3
    mbar = rho0 * math.pi**1.5 * a * b * c * math.gamma(2.0) / math.gamma(3.5)
    bar = FerrersPotential(
        amp=G * mbar / (VO**2 * RO), a=a / RO, n=1, b=b / a, c=c / a, omegab=OMEGA_P * RO / VO, pa=0.0, ro=RO, vo=VO
    )
    return bulge, disc, bar, mbar


def bar_m0_vc2(bar, r_kpc, nphi=16):
    """v_c^2 of the bar's azimuthally averaged radial force, (km/s)^2."""
    phis = (np.arange(nphi) + 0.5) * 2 * math.pi / nphi
    fr = np.mean([bar.Rforce(r_kpc / RO, 0.0, phi=p, t=0.0, use_physical=False) for p in phis])
    return -r_kpc / RO * fr * VO**2


def initial_conditions(bulge, disc, bar):
    xs = 0.5 + 4.5 * np.arange(N_ORBITS) / (N_ORBITS - 1)
    vc_axi = np.array([vcirc([bulge, disc], x / RO, use_physical=False) * VO for x in xs])
    vc = np.sqrt(vc_axi**2 + np.array([bar_m0_vc2(bar, x) for x in xs]))
    return xs, vc_axi, vc


def orbits_of(xs, vt):
    # [R, vR, vT, z, vz, phi] in natural units: on the major axis, moving tangentially.
    vxvv = np.array([[x / RO, 0.0, v / VO, 0.0, 0.0, 0.0] for x, v in zip(xs, vt)])
    return Orbit(vxvv, ro=RO, vo=VO)


def main():
    warnings.simplefilter("ignore")
    import galpy

    bulge, disc, bar, mbar = make_potentials()
    t_bar = 2 * math.pi / OMEGA_P  # kpc/(km/s)
    out = {"galpy": galpy.__version__, "model": "S", "orbits": N_ORBITS, "bar_periods": PERIODS}

    # Check the galpy model against `barflow model data/models/S.toml` (m = 0 speeds at 1 kpc:
    # bulge 200.65, disc 18.71, bar 55.72 km/s; bar mass 7.4996e9 Msun).
    out["check_vc_1kpc"] = {
        "bulge": vcirc(bulge, 1.0 / RO, use_physical=False) * VO,
        "disk": vcirc(disc, 1.0 / RO, use_physical=False) * VO,
        "bar_m0": math.sqrt(bar_m0_vc2(bar, 1.0)),
        "bar_mass": mbar,
    }
    xs, vc_axi, vc = initial_conditions(bulge, disc, bar)

    # (c) one Ferrers force: Rforce + phitorque at fresh points (no cache hits).
    rng = np.random.default_rng(1)
    pts = rng.uniform(0.2, 6.0, size=(300, 2))
    t0 = time.perf_counter()
    for x, y in pts:
        R, phi = math.hypot(x, y) / RO, math.atan2(y, x)
        bar.Rforce(R, 0.0, phi=phi, t=0.0, use_physical=False)
        bar.phitorque(R, 0.0, phi=phi, t=0.0, use_physical=False)
    per_force = (time.perf_counter() - t0) / len(pts)
    out["ferrers_force_us"] = per_force * 1e6

    # (b) bulge + disc, all in C, one core.
    o = orbits_of(xs, vc_axi)
    ts = np.linspace(0.0, PERIODS * t_bar / RO * VO, 2)
    t0 = time.perf_counter()
    o.integrate(ts, [bulge, disc], method="dop853_c", numcores=1, rtol=1e-12, atol=1e-12, progressbar=False)
    secs_c = time.perf_counter() - t0
    e = o.E(ts, pot=[bulge, disc], use_physical=False)
    drift = float(np.max(np.abs((e[:, -1] - e[:, 0]) / e[:, 0])))
    out["c_axisymmetric"] = {
        "seconds": secs_c,
        "orbits_per_second": N_ORBITS / secs_c,
        "max_relative_energy_drift": drift,
    }

    # (a) the barred model with the Python DOP853: a few orbits for a fraction of the time.
    idx = np.linspace(0, N_ORBITS - 1, N_FERRERS).astype(int)
    o = orbits_of(xs[idx], vc[idx])
    ts = np.linspace(0.0, PERIODS_FERRERS * t_bar / RO * VO, 2)
    t0 = time.perf_counter()
    o.integrate(ts, [bulge, disc, bar], method="dop853", numcores=1, rtol=1e-12, atol=1e-12, progressbar=False)
    secs = time.perf_counter() - t0
    # E_J = E - Omega_p L_z is conserved in the rotating potential.
    ej = o.Jacobi(ts, pot=[bulge, disc, bar], OmegaP=OMEGA_P * RO / VO, use_physical=False)
    ej_drift = float(np.max(np.abs((ej[:, -1] - ej[:, 0]) / ej[:, 0])))
    scale = (N_ORBITS / N_FERRERS) * (PERIODS / PERIODS_FERRERS)
    out["python_ferrers"] = {
        "timed_orbits": N_FERRERS,
        "timed_bar_periods": PERIODS_FERRERS,
        "timed_seconds": secs,
        "scaled_seconds_200x10": secs * scale,
        "orbits_per_second": N_ORBITS / (secs * scale),
        "max_relative_ej_drift": ej_drift,
        "note": "timed on a subset and scaled linearly to 200 orbits x 10 bar periods",
    }
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
