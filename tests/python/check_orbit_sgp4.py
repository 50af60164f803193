#!/usr/bin/env python3
"""Independent oracle for radnav-transit's orbit pass (crates/radnav-transit/src/orbit/).

Everything here is written from the textbook formulas, not from the Rust code:

* SGP4 propagation: the `sgp4` pip package (Vallado's C++ code, WGS72 constants, the
  constants TLEs are fitted with);
* TEME -> ECEF (pseudo-Earth-fixed, polar motion neglected, UT1 = UTC): rotation about z
  by the IAU-82 GMST of Vallado's `gstime`, velocity minus omega x r;
* ECEF -> ENU at a WGS84 geodetic site: the site's ECEF position from the ellipsoid
  formula, then the rotation [[-sin lon, cos lon, 0], [-sin lat cos lon, -sin lat sin lon,
  cos lat], [cos lat cos lon, cos lat sin lon, sin lat]].

* pass selection (`--write-passes`, `--truth`): skyfield's `EarthSatellite.find_events`
  (rise, culmination, set; its own TEME -> ITRS -> topocentric chain on a WGS84 site),
  the culmination then refined by golden-section search on skyfield's altitude, the
  rise and set by bisection, and the least range by a least-squares cubic through
  skyfield's distance. UT1 - UTC is fixed per case through a constant Delta T (TT - UT1),
  so that radnav can be given the same value (`ut1_minus_utc_s`).

Usage:
  pip install sgp4 numpy skyfield
  # write the pass-selection golden file the Rust tests compare against (commit it):
  python3 tests/python/check_orbit_sgp4.py --write-passes scenarios/elements/oracle-skyfield-passes.json
  # write the golden file the Rust tests compare against (commit it):
  python3 tests/python/check_orbit_sgp4.py --write scenarios/elements/oracle-python-sgp4.json
  # check a simulated orbit pass (truth.json of `radnav transit simulate`):
  radnav transit simulate --scenario scenarios/transit-iss.toml --out /tmp/iss
  python3 tests/python/check_orbit_sgp4.py --truth /tmp/iss/truth.json \
      --elements scenarios/elements/iss-2008.tle
  # list passes over a site, 15 s samples (used to choose the scenarios):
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


def state(sat, minutes, site, ut1_minus_utc_s=0.0):
    jd = sat.jdsatepoch + sat.jdsatepochF + minutes / 1440.0
    # Split for precision like sgp4 does.
    e, r, v = sat.sgp4_tsince(minutes)
    if e != 0:
        raise RuntimeError(f"sgp4 error {e} at {minutes} min")
    # GMST of the UT1 instant.
    gmst = gstime(sat.jdsatepoch, sat.jdsatepochF + (minutes + ut1_minus_utc_s / 60.0) / 1440.0)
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
        top = None
        while t <= span_min:
            s = state(sat, t, site)
            if s["elevation_deg"] > 0:
                if not up:
                    up, best, top = True, s, s
                else:
                    if s["range_m"] < best["range_m"]:
                        best = s
                    if s["elevation_deg"] > top["elevation_deg"]:
                        top = s
            elif up:
                up = False
                print(f"{name}: culmination sample at {top['minutes']:.2f} min, el {top['elevation_deg']:.1f} deg; "
                      f"closest sample at {best['minutes']:.2f} min, el {best['elevation_deg']:.1f} deg, "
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
    dut1 = o.get("ut1_minus_utc_s", 0.0)
    s = state(sat, t, site, dut1)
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
    p = o.get("pass")
    if p is not None and "culmination_min" in p:
        try:
            import skyfield  # noqa: F401
        except ImportError:
            print("(skyfield not installed: pass selection not checked; pip install skyfield)")
        else:
            # The same pass as skyfield finds it (a window around radnav's rise and set).
            elements_path = Path(elements)
            sky = skyfield_pass(elements_path, str(o["norad_id"]), site, p["rise_min"] - 1.0,
                                p["set_min"] - p["rise_min"] + 2.0, 0.0, dut1)
            cmp("pass culmination_elevation_deg", p["culmination_elevation_deg"],
                sky["culmination_elevation_deg"], 1e-8)
            cmp("pass culmination_min (find_events)", p["culmination_min"],
                sky["find_events"]["culmination_min"], 0.5 / 60.0)
            tol = max(1e-4, math.sqrt(2e-9 / abs(sky["elevation_second_derivative_degps2"]))) / 60.0
            cmp("pass culmination_min (refined)", p["culmination_min"], sky["culmination_min"], tol)
            cmp("pass rise_min", p["rise_min"], sky["rise_min"], 1e-4 / 60.0)
            cmp("pass set_min", p["set_min"], sky["set_min"], 1e-4 / 60.0)
            if sky["closest"] is not None:
                cl = sky["closest"]
                tol = max(1e-4, math.sqrt(2e-5 / cl["range_second_derivative_mps2"])) / 60.0
                cmp("pass closest_min", p["closest_min"], cl["closest_min"], tol)
                cmp("pass closest_range_m", p["closest_range_m"], cl["closest_range_m"], 1e-3)
    if fails:
        sys.exit(f"FAILED: {', '.join(fails)}")
    print("orbit truth agrees with the python-sgp4 oracle (and skyfield's pass, if checked)")


# Pass-selection cases: (file, object, (lat deg, lon deg, height m), search start min,
# search span min, least culmination deg, UT1 - UTC s or "epoch" for skyfield's own
# IERS value at the element set's epoch), and why each is there.
PASS_CASES = [
    ("scenarios/elements/iss-2008.tle", None, (50.0, 30.5, 180.0), 0.0, 1440.0, 20.0, 0.0,
     "the preset `iss` pass (LEO, culmination and least range within 0.1 s)"),
    ("scenarios/elements/iss-2008.tle", None, (50.0, 30.5, 180.0), 0.0, 1440.0, 20.0, "epoch",
     "the same with the IERS UT1 - UTC of 2008-09-20"),
    ("scenarios/elements/vallado-leo.tle", "DELTA 1 DEB", (50.0, 30.5, 180.0), 0.0, 1440.0, 40.0, 0.0,
     "the preset `debris` pass (decaying LEO)"),
    ("scenarios/elements/vallado-high.tle", "MOLNIYA 2-14", (50.0, 30.5, 0.0), 600.0, 840.0, 30.0, 0.0,
     "Molniya apogee pass: culminates at 65.5 deg, least range on the horizon at its rise"),
    ("scenarios/elements/vallado-high.tle", "MOLNIYA 2-14", (50.0, 30.5, 0.0), 600.0, 840.0, 30.0, "epoch",
     "the same with the IERS UT1 - UTC of 2006-06-25 (0.196 s)"),
    ("scenarios/elements/vallado-high.tle", "MOLNIYA 1-36", (50.0, 30.5, 0.0), 600.0, 840.0, 66.0, 0.0,
     "one pass with two maxima (68.0 and 64.7 deg): the culmination is the higher"),
    ("scenarios/elements/vallado-high.tle", "MOLNIYA 1-83", (0.0, 60.0, 0.0), 680.0, 760.0, 20.0, 0.0,
     "eccentric pass whose least range r.v = 0 with SGP4's velocity puts 0.16 s off"),
    ("scenarios/elements/vallado-high.tle", "MOLNIYA 2-14", (-30.0, -70.0, 0.0), 580.0, 860.0, 20.0, "epoch",
     "Molniya perigee pass, 85 min long"),
    ("scenarios/elements/vallado-high.tle", "EUTELSAT 1-F1", (50.0, 30.5, 0.0), 0.0, 1440.0, 5.0, 0.0,
     "inclined geosynchronous orbit (11.4 deg): a 10 h pass culminating at 6.4 deg"),
    ("scenarios/elements/vallado-high.tle", "24208", (-33.9, 151.2, 0.0), 0.0, 1440.0, 10.0, "epoch",
     "geosynchronous, up all day: culmination at 55 deg inside the window"),
]


def sat_by_name(path, obj):
    sets = read_tles(path)
    if obj is None:
        return sets[0]
    for name, l1, l2 in sets:
        if (name and name.strip().upper() == obj.upper()) or str(sat_of(l1, l2).satnum) == obj.lstrip("0"):
            return name, l1, l2
    raise SystemExit(f"no object {obj} in {path}")


def golden(f, lo, hi, tol):
    """Minimum of f on [lo, hi] by golden-section search to a bracket of tol."""
    g = (math.sqrt(5) - 1) / 2
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    fa, fb = f(a), f(b)
    while hi - lo > tol:
        if fa < fb:
            hi, b, fb = b, a, fa
            a = hi - g * (hi - lo)
            fa = f(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = f(b)
    return 0.5 * (lo + hi)


def bisect_root(f, lo, hi, tol):
    flo = f(lo)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (f(mid) < 0) == (flo < 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def skyfield_pass(path, obj, site, start, span, min_peak, dut1):
    """The first pass in [start, start + span] min after the epoch whose greatest altitude
    is at least min_peak, as skyfield finds it; minutes after the epoch."""
    from skyfield.api import EarthSatellite, load, wgs84

    name, l1, l2 = sat_by_name(path, obj)
    ts_iers = load.timescale()
    ep = EarthSatellite(l1, l2, name, ts_iers).epoch
    if dut1 == "epoch":
        dut1 = float(ep.dut1)
    # TT - UTC at the epoch, then Delta T = TT - UT1 constant so that UT1 - UTC = dut1.
    tt_minus_utc = float(ep.delta_t + ep.dut1)
    ts = load.timescale(delta_t=tt_minus_utc - dut1)
    sat = EarthSatellite(l1, l2, name, ts)
    top = wgs84.latlon(site[0], site[1], elevation_m=site[2])
    diff = sat - top
    whole = math.floor(sat.epoch.tt)
    frac0 = sat.epoch.tt - whole  # (minutes are added to the fraction: no 47 us grid)

    def at(m):
        return diff.at(ts.tt_jd(whole, frac0 + np.asarray(m) / 1440.0))

    def alt(m):
        return at(m).altaz()[0].degrees

    def dist(m):
        return at(m).distance().m

    t, ev = sat.find_events(top, ts.tt_jd(whole, frac0 + start / 1440.0),
                            ts.tt_jd(whole, frac0 + (start + span) / 1440.0), 0.0)
    mins = [(ti.tt - whole - frac0) * 1440.0 for ti in t]
    # Group into passes: (rise or None, [culmination minutes], set or None).
    passes, cur = [], None
    for m, e in zip(mins, ev):
        if e == 0:
            cur = [m, [], None]
        else:
            if cur is None:
                cur = [None, [], None]
            if e == 1:
                cur[1].append(m)
            else:
                cur[2] = m
                passes.append(cur)
                cur = None
    if cur is not None:
        passes.append(cur)
    for rise, culms, set_ in passes:
        if not culms:
            continue
        tc0 = max(culms, key=lambda m: float(alt(m)))
        if float(alt(tc0)) < min_peak:
            continue
        # Refinements on skyfield's own functions (find_events stops at half a second).
        tol = 1e-5 / 60.0
        tc = golden(lambda m: -float(alt(m)), tc0 - 1.0 / 60, tc0 + 1.0 / 60, tol)
        rise_r = (bisect_root(lambda m: float(alt(m)), rise - 1.0 / 60, rise + 1.0 / 60, tol)
                  if rise is not None else start)
        set_r = (bisect_root(lambda m: float(alt(m)), set_ - 1.0 / 60, set_ + 1.0 / 60, tol)
                 if set_ is not None else start + span)
        # Least range: 15 s samples over the pass, golden-section on the best, then a
        # least-squares cubic through 401 distances over +-2 s (its derivative's root).
        grid = np.arange(rise_r, set_r, 0.25)
        d = dist(grid)
        k = int(np.argmin(d))
        closest = None
        if 0 < k < len(grid) - 1:
            tg = golden(lambda m: float(dist(m)), grid[k - 1], grid[k + 1], tol)
            u = np.linspace(-2.0, 2.0, 401)
            c3, c2, c1, c0 = np.polyfit(u, dist(tg + u / 60.0) - float(dist(tg)), 3)
            roots = [r.real for r in np.roots([3 * c3, 2 * c2, c1]) if abs(r.imag) < 1e-12]
            ur = min(roots, key=abs)
            tcl = tg + ur / 60.0
            closest = {"closest_min": tcl, "closest_range_m": float(dist(tcl)),
                       "closest_elevation_deg": float(alt(tcl)),
                       "range_second_derivative_mps2": 2 * c2}
        el = lambda m: float(alt(m))
        h = 1.0 / 60
        return {
            "ut1_minus_utc_s": dut1,
            "find_events": {"rise_min": rise, "culmination_min": tc0, "set_min": set_,
                            "culmination_elevation_deg": el(tc0)},
            "rise_min": rise_r, "set_min": set_r,
            "culmination_min": tc, "culmination_elevation_deg": el(tc),
            # Elevation's curvature at the culmination, deg/s^2 (for the time tolerance).
            "elevation_second_derivative_degps2": (el(tc + h) + el(tc - h) - 2 * el(tc)) / 1.0,
            "closest": closest,
        }
    return None


def write_passes(path):
    import skyfield

    out = {"generator": "tests/python/check_orbit_sgp4.py --write-passes (skyfield "
           + skyfield.__version__ + ", sgp4 " + __import__("sgp4").__version__ + ")",
           "cases": []}
    for f, obj, site, start, span, min_peak, dut1, why in PASS_CASES:
        r = skyfield_pass(ROOT / f, obj, site, start, span, min_peak, dut1)
        if r is None:
            raise SystemExit(f"{f} {obj}: skyfield finds no pass")
        out["cases"].append({
            "file": f, "object": obj, "why": why,
            "site": {"latitude_deg": site[0], "longitude_deg": site[1], "height_m": site[2]},
            "search_start_min": start, "search_span_min": span,
            "min_peak_elevation_deg": min_peak, "skyfield": r,
        })
        print(f"{obj or f}: culmination {r['culmination_min']:.4f} min {r['culmination_elevation_deg']:.4f} deg")
    Path(path).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write")
    ap.add_argument("--write-passes")
    ap.add_argument("--passes")
    ap.add_argument("--site", default="50.0,30.5,180")
    ap.add_argument("--truth")
    ap.add_argument("--elements")
    a = ap.parse_args()
    if a.write:
        write(a.write)
    elif a.write_passes:
        write_passes(a.write_passes)
    elif a.passes:
        passes(a.passes, tuple(float(x) for x in a.site.split(",")))
    elif a.truth:
        check_truth(a.truth, a.elements)
    else:
        ap.print_help()


if __name__ == "__main__":
    main()
