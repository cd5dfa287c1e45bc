#!/usr/bin/env python3
"""Check a barflow snapshot with h5py (the reference HDF5 C library underneath).

usage: check_snapshot.py SNAPSHOT.hdf5 SIDECAR.json [READER_CMD ...]

1. Reads SNAPSHOT with h5py and asserts the GADGET/SWIFT layout: groups, dataset shapes and
   dtypes, /Header attributes, /Parameters, /Units, and that every value equals the JSON sidecar
   written with it (exactly: floats bit for bit).
2. If READER_CMD is given (e.g. `write_test_snapshot --read`), rewrites the snapshot with h5py
   into a new file in libhdf5's default format and runs `READER_CMD NEWFILE`, which must print
   the same values as JSON: barflow's reader reads what libhdf5 writes.
"""

import json
import math
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

failures = []
passed = [0]


def check(cond, what):
    if cond:
        passed[0] += 1
    else:
        failures.append(what)
        print(f"FAIL: {what}")


def same_bits(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check_layout(path, side):
    n = len(side["pos"])
    with h5py.File(path, "r") as f:
        for g in ["Header", "PartType0", "Parameters", "Units"]:
            check(g in f and isinstance(f[g], h5py.Group), f"group /{g} present")

        h = f["Header"].attrs
        npart = np.asarray(h["NumPart_ThisFile"])
        check(npart.shape == (6,) and npart.dtype.kind in "iu", "NumPart_ThisFile is 6 integers")
        check(list(npart) == [n, 0, 0, 0, 0, 0], f"NumPart_ThisFile = [N,0,...] with N = {n}")
        total = np.asarray(h["NumPart_Total"])
        high = np.asarray(h["NumPart_Total_HighWord"])
        check(total.shape == (6,) and high.shape == (6,), "NumPart_Total(_HighWord) are 6-element arrays")
        check(int(total[0]) + (int(high[0]) << 32) == n and not total[1:].any(), "NumPart_Total = N in slot 0")
        mt = np.asarray(h["MassTable"])
        check(mt.shape == (6,) and mt.dtype == np.float64 and not mt.any(), "MassTable is 6 float64 zeros")
        check(same_bits(h["Time"], side["time_gyr"]), "Time equals the sidecar (Gyr)")
        check(float(h["Redshift"]) == 0.0, "Redshift = 0")
        check(int(h["NumFilesPerSnapshot"]) == 1, "NumFilesPerSnapshot = 1")
        check(int(h["Dimension"]) == 2, "Dimension = 2")
        extent = max((abs(c) for p in side["pos"] for c in p), default=0.0)
        check(float(h["BoxSize"]) >= 2 * extent, "BoxSize holds every particle")
        for flag in ["Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"]:
            check(flag in h and int(h[flag]) == 0, f"{flag} = 0")
        check(int(h["Flag_DoublePrecision"]) == 1, "Flag_DoublePrecision = 1")

        g = f["PartType0"]
        want = {
            "Coordinates": ((n, 3), np.float64),
            "Velocities": ((n, 3), np.float64),
            "Masses": ((n,), np.float64),
            "SmoothingLength": ((n,), np.float64),
            "Density": ((n,), np.float64),
            "ParticleIDs": ((n,), np.uint64),
        }
        for name, _ in side["extra"]:
            want[name] = ((n,), np.float64)
        check(set(g.keys()) == set(want), f"/PartType0 holds exactly {sorted(want)}")
        for name, (shape, dtype) in want.items():
            if name in g:
                d = g[name]
                check(d.shape == shape, f"{name} shape {d.shape} == {shape}")
                check(d.dtype == dtype, f"{name} dtype {d.dtype} == {np.dtype(dtype)}")

        c = g["Coordinates"][...]
        v = g["Velocities"][...]
        check(same_bits(c[:, :2], side["pos"]), "Coordinates x, y equal the sidecar")
        check(same_bits(v[:, :2], side["vel"]), "Velocities equal the sidecar")
        check(not c[:, 2].any() and not v[:, 2].any(), "z and v_z are 0")
        check(same_bits(g["Masses"][...], side["mass"]), "Masses equal the sidecar")
        check(same_bits(g["SmoothingLength"][...], side["h"]), "SmoothingLength equals the sidecar")
        check(same_bits(g["Density"][...], side["density"]), "Density equals the sidecar")
        check(g["ParticleIDs"][...].tolist() == side["ids"], "ParticleIDs equal the sidecar")
        for name, values in side["extra"]:
            check(same_bits(g[name][...], values), f"extra dataset {name} equals the sidecar")
        if n:
            # point symmetry: the sample's partners sit at -r with -v
            check(np.array_equal(c[0::2, :2], -c[1::2, :2]), "partners at -r")

        p = f["Parameters"].attrs
        check(text(p["run_toml"]) == side["run_toml"], "run_toml is stored whole")
        check(text(p["model_toml"]) == side["model_toml"], "model_toml is stored whole")
        for name, kind, value in side["parameters"]:
            check(name in p, f"parameter {name} present")
            if name not in p:
                continue
            a = p[name]
            if kind == "float":
                check(isinstance(a, np.float64) and same_bits(a, value), f"parameter {name} = {value} (float64)")
            elif kind == "int":
                check(isinstance(a, np.int64) and int(a) == value, f"parameter {name} = {value} (int64)")
            elif kind == "bool":
                check(isinstance(a, np.uint8) and bool(a) == value, f"parameter {name} = {value} (uint8 0/1)")
            else:
                check(isinstance(a, str) and a == value, f"parameter {name} = {value!r} (str)")
        extra_keys = set(p.keys()) - {"run_toml", "model_toml"} - {k for k, _, _ in side["parameters"]}
        check(not extra_keys, f"no unexpected /Parameters attributes ({sorted(extra_keys)})")

        u = f["Units"].attrs
        kpc, msun = 3.085677581491367e21, 1.98841e33
        check(math.isclose(float(u["Unit length in cgs (U_L)"]), kpc, rel_tol=1e-12), "U_L = 1 kpc")
        check(math.isclose(float(u["Unit mass in cgs (U_M)"]), msun, rel_tol=1e-12), "U_M = 1 Msun")
        check(float(u["Unit velocity in cgs (U_V)"]) == 1e5, "U_V = 1 km/s")
        check(math.isclose(float(u["Unit time in cgs (U_t)"]), kpc / 1e5, rel_tol=1e-12), "U_t = kpc/(km/s)")
        for key, unit in [("Coordinates", "kpc"), ("Velocities", "km/s"), ("Masses", "Msun"),
                          ("SmoothingLength", "kpc"), ("Time", "Gyr"), ("Density", "Msun/kpc^2")]:
            check(key in u and text(u[key]).startswith(unit), f"/Units says {key} in {unit}")

    leftovers = [e for e in os.listdir(os.path.dirname(os.path.abspath(path))) if ".tmp-" in e]
    check(not leftovers, f"no temporary files left ({leftovers})")


def check_reader_on_h5py_file(path, side, reader):
    """Copy the snapshot with h5py (libhdf5's default, superblock v0 format) and read it back."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = os.path.join(tmp, "snapshot_h5py.hdf5")
        with h5py.File(path, "r") as src, h5py.File(copy, "w") as dst:
            for name in src:
                src.copy(name, dst)
            # Re-create the string attributes as h5py writes them (variable-length str).
            for key, value in src["Parameters"].attrs.items():
                dst["Parameters"].attrs[key] = value
        out = subprocess.run(reader + [copy], capture_output=True, text=True)
        check(out.returncode == 0, f"barflow reads the h5py-written copy ({out.stderr.strip()})")
        if out.returncode != 0:
            return
        got = json.loads(out.stdout)
        for key in ["time_gyr", "pos", "vel", "mass", "h", "density"]:
            check(same_bits(got[key], side[key]), f"barflow read {key} from the h5py copy exactly")
        check(got["ids"] == side["ids"], "barflow read ParticleIDs from the h5py copy")
        for key in ["run_toml", "model_toml", "parameters"]:
            check(got[key] == side[key], f"barflow read {key} from the h5py copy")
        check([e[0] for e in got["extra"]] == [e[0] for e in side["extra"]], "extra datasets in order")
        for (_, a), (_, b) in zip(got["extra"], side["extra"]):
            check(same_bits(a, b), "extra values equal")

        # And a truncated copy is refused with exit code 2, not a crash.
        cut = os.path.join(tmp, "cut.hdf5")
        with open(path, "rb") as fi, open(cut, "wb") as fo:
            fo.write(fi.read()[: os.path.getsize(path) // 2])
        out = subprocess.run(reader + [cut], capture_output=True, text=True)
        check(out.returncode == 2 and "truncated" in out.stderr, f"truncated file gives exit 2 ({out.stderr.strip()})")


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    path, side_path, reader = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(side_path) as fh:
        side = json.load(fh)
    print(f"h5py {h5py.__version__}, HDF5 {h5py.version.hdf5_version}: checking {path} ({len(side['pos'])} particles)")
    check_layout(path, side)
    if reader:
        check_reader_on_h5py_file(path, side, reader)
    print(f"h5py: {passed[0]} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
