#!/usr/bin/env python3
"""Independent oracle for radnav-transit's orbit pass (crates/radnav-transit/src/orbit.rs).

Everything here is written from the textbook formulas, not from the Rust code:

* SGP4 propagation: the `sgp4` pip package (Vallado's C++ code, WGS72 constants, the
  constants TLEs are fitted with);
* TEME -> ECEF (pseudo-Earth-fixed, polar motion neglected, UT1 = UTC): rotation about z
  by the IAU-82 GMST of Vallado's `gstime`, velocity minus omega x r;
* ECEF -> ENU at a WGS84 geodetic site: the site's ECEF position from the ellipsoid
  formula, then the rotation [[-sin lon, cos lon, 0], [-sin lat cos lon, -sin lat sin lon,
  cos lat], [cos lat cos lon, cos lat sin lon, sin lat]].

Usage:
  pip install sgp4 numpy
  # write the golden file the Rust tests compare against (commit it):
  python3 tests/python/check_orbit_sgp4.py --write scenarios/elements/oracle-python-sgp4.json
  # check a simulated orbit pass (truth.json of `radnav transit simulate`):
  radnav transit simulate --scenario scenarios/transit-iss.toml --out /tmp/iss
  python3 tests/python/check_orbit_sgp4.py --truth /tmp/iss/truth.json \
      --elements scenarios/elements/iss-2008.tle
  # list passes over a site (used to choose the scenarios):
  python3 tests/python/check_orbit_sgp4.py --passes scenarios/elements/iss-2008.tle \
      --site 50.0,30.5,180
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from sgp4.api import WGS72, Satrec

OMEGA_EARTH = 7.292115146706979e-5  # rad/s (Vallado, IERS value for the PEF frame)
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563

ROOT = Path(__file__).resolve().parents[2]
FILES = ["scenarios/elements/iss-2008.tle", "scenarios/elements/vallado-leo.tle"]
TIMES_MIN = [0.0, 7.5, 45.0, 120.0, 600.0]
SITE = (50.0, 30.5, 180.0)  # lat deg, lon deg, height m (the golden file's site)


def read_tles(path):
    lines = [l.rstrip() for l in Path(path).read_text().splitlines() if l.strip() and not l.startswith("#")]
    out = []
    name = None
    i = 0
    while i < len(lines):
        if lines[i].startswith("1 "):
            out.append((name, lines[i], lines[i + 1]))
            name = None
            i += 2
        else:
            name = lines[i].strip()
            i += 1
    return out


def gstime(jd_whole, jd_frac):
    """Vallado's gstime: IAU-82 GMST, radians in [0, 2 pi), the UT1 Julian date given as
    whole + fraction (so that the date itself does not cost precision; the formula's own
    size, ~2e7 rad before the modulo, limits it to a few 1e-9 rad)."""
    tut1 = ((jd_whole - 2451545.0) + jd_frac) / 36525.0
    temp = (-6.2e-6 * tut1**3 + 0.093104 * tut1**2
            + (876600.0 * 3600 + 8640184.812866) * tut1 + 67310.54841)
    temp = math.fmod(temp * math.pi / 180.0 / 240.0, 2 * math.pi)
    if temp < 0:
        temp += 2 * math.pi
    return temp


def teme_to_ecef(r_km, v_kms, gmst):
    c, s = math.cos(gmst), math.sin(gmst)
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    r = rot @ (np.array(r_km) * 1e3)
    v = rot @ (np.array(v_kms) * 1e3) - np.cross([0.0, 0.0, OMEGA_EARTH], r)
    return r, v


def site_ecef(lat_deg, lon_deg, h):
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    e2 = WGS84_F * (2 - WGS84_F)
    n = WGS84_A / math.sqrt(1 - e2 * math.sin(lat) ** 2)
    return np.array([(n + h) * math.cos(lat) * math.cos(lon),
                     (n + h) * math.cos(lat) * math.sin(lon),
                     (n * (1 - e2) + h) * math.sin(lat)])


def enu_rot(lat_deg, lon_deg):
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    return np.array([
        [-math.sin(lon), math.cos(lon), 0.0],
        [-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)],
        [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)],
    ])


def state(sat, minutes, site):
    jd = sat.jdsatepoch + sat.jdsatepochF + minutes / 1440.0
    # Split for precision like sgp4 does.
    e, r, v = sat.sgp4_tsince(minutes)
    if e != 0:
        raise RuntimeError(f"sgp4 error {e} at {minutes} min")
    gmst = gstime(sat.jdsatepoch, sat.jdsatepochF + minutes / 1440.0)
    re, ve = teme_to_ecef(r, v, gmst)
    rot = enu_rot(site[0], site[1])
    renu = rot @ (re - site_ecef(*site))
    venu = rot @ ve
    az = math.degrees(math.atan2(renu[0], renu[1])) % 360.0
    el = math.degrees(math.atan2(renu[2], math.hypot(renu[0], renu[1])))
    return {
        "minutes": minutes,
        "jd_utc": jd,
        "teme_position_km": list(r),
        "teme_velocity_kmps": list(v),
        "gmst_rad": gmst,
        "ecef_position_m": re.tolist(),
        "ecef_velocity_mps": ve.tolist(),
        "enu_position_m": renu.tolist(),
        "enu_velocity_mps": venu.tolist(),
        "azimuth_deg": az,
        "elevation_deg": el,
        "range_m": float(np.linalg.norm(renu)),
    }


def sat_of(l1, l2):
    return Satrec.twoline2rv(l1, l2, WGS72)


def write(path):
    out = {"site": {"latitude_deg": SITE[0], "longitude_deg": SITE[1], "height_m": SITE[2]},
           "generator": "tests/python/check_orbit_sgp4.py --write (pip sgp4 "
           + __import__("sgp4").__version__ + ", WGS72)",
           "sets": []}
    for f in FILES:
        for name, l1, l2 in read_tles(ROOT / f):
            sat = sat_of(l1, l2)
            out["sets"].append({
                "file": f, "name": name, "norad_id": sat.satnum,
                "states": [state(sat, t, SITE) for t in TIMES_MIN],
            })
    Path(path).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")


def passes(path, site, span_min=1440.0, step=0.25):
    for name, l1, l2 in read_tles(path):
        sat = sat_of(l1, l2)
        t = 0.0
        best = None
        up = False
        while t <= span_min:
            s = state(sat, t, site)
            if s["elevation_deg"] > 0:
                if not up:
                    up, best = True, s
                elif s["range_m"] < best["range_m"]:
                    best = s
            elif up:
                up = False
                print(f"{name}: closest at {best['minutes']:.2f} min, el {best['elevation_deg']:.1f} deg, "
                      f"az {best['azimuth_deg']:.1f}, range {best['range_m']/1e3:.1f} km")
            t += step


def check_truth(truth_path, elements):
    truth = json.loads(Path(truth_path).read_text())
    o = truth["orbit"]
    sets = read_tles(elements)
    match = [s for s in sets if sat_of(s[1], s[2]).satnum == o["norad_id"]]
    if not match:
        sys.exit(f"norad id {o['norad_id']} not in {elements}")
    sat = sat_of(match[0][1], match[0][2])
    site = (o["site"]["latitude_deg"], o["site"]["longitude_deg"], o["site"]["height_m"])
    t = o["pointing_min"]
    s = state(sat, t, site)
    fails = []

    def cmp(what, got, want, tol):
        err = abs(got - want)
        ok = err <= tol
        print(f"{what:>28}: radnav {got:.9g}  oracle {want:.9g}  |diff| {err:.3g} (tol {tol:g}) {'ok' if ok else 'FAIL'}")
        if not ok:
            fails.append(what)

    for k in range(3):
        cmp(f"enu_position_m[{k}]", o["enu_position_m"][k], s["enu_position_m"][k], 1.0)
        cmp(f"enu_velocity_mps[{k}]", o["enu_velocity_mps"][k], s["enu_velocity_mps"][k], 1e-3)
    cmp("object_elevation_deg", o["object_elevation_deg"], s["elevation_deg"], 1e-4)
    cmp("object_azimuth_deg", o["object_azimuth_deg"], s["azimuth_deg"], 1e-4)
    cmp("range_m", o["range_m"], s["range_m"], 1.0)
    # The picture-plane speed at the pointing time: |v| perpendicular to the line of sight.
    u = np.array(s["enu_position_m"]) / s["range_m"]
    v = np.array(s["enu_velocity_mps"])
    vperp = np.linalg.norm(v - u * (u @ v))
    if o.get("offset_x_m", 0.0) == 0.0 and o.get("offset_y_m", 0.0) == 0.0:
        cmp("v_f_mps", truth["v_f_mps"], vperp, 1e-3)
        cmp("radial_velocity_mps", truth["radial_velocity_mps"], float(u @ v), 1e-3)
    if fails:
        sys.exit(f"FAILED: {', '.join(fails)}")
    print("orbit truth agrees with the python-sgp4 oracle")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write")
    ap.add_argument("--passes")
    ap.add_argument("--site", default="50.0,30.5,180")
    ap.add_argument("--truth")
    ap.add_argument("--elements")
    a = ap.parse_args()
    if a.write:
        write(a.write)
    elif a.passes:
        passes(a.passes, tuple(float(x) for x in a.site.split(",")))
    elif a.truth:
        check_truth(a.truth, a.elements)
    else:
        ap.print_help()


if __name__ == "__main__":
    main()
