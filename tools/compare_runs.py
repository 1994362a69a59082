#!/usr/bin/env python3
"""Compare scored stores scene by scene, and each against the generator's truth.

    tools/compare_runs.py --fleet DIR REF.db OTHER.db [OTHER2.db ...]

REF.db / OTHER.db: stores scored by `score_bench --fleet DIR --keep-db FILE`
(or `ltdscore score`) with different reconstruction options. For every scene
passage found in both, prints the distribution of

  * the relative difference of the peak tensile / compressive coupler force
    and the difference of the mean speed error, OTHER against REF (what the
    option changes numerically), and
  * each store's peak-force error against the truth file of the trip
    (<record>.truth.json in DIR) and its mean speed error (what users see).

Exit 0; 2 on bad arguments. Python standard library only.
"""
import argparse
import json
import os
import sqlite3
import statistics
import sys

QUERY = """
SELECT f.name, s.scene_id, s.max_tensile_kn, s.max_compressive_kn, s.speed_error_mean_kmh
FROM current_scene_results s
JOIN trips t ON t.id = s.trip_id
JOIN files f ON f.id = t.file_id
WHERE s.reconstruction_ok = 1
"""


def load(db):
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    out = {}
    for name, scene, ten, comp, err in con.execute(QUERY):
        record = name.split("#")[0]
        out[(record, scene)] = (ten, comp, err)
    con.close()
    return out


def truth(fleet, record, cache={}):
    if record not in cache:
        # <stem>.<ext> (LKJ exports end in a device number) -> <stem>.truth.json
        path = os.path.join(fleet, record.rsplit(".", 1)[0] + ".truth.json")
        scenes = {}
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                for s in json.load(f)["scenes"]:
                    scenes[s["id"]] = (s["max_tensile_coupler_force"]["force_kn"],
                                       s["max_compressive_coupler_force"]["force_kn"])
        cache[record] = scenes
    return cache[record]


def summary(values):
    if not values:
        return "n 0"
    a = sorted(values)
    q = lambda p: a[min(len(a) - 1, int(p * (len(a) - 1) + 0.5))]
    return (f"n {len(a)}  mean {statistics.fmean(a):+.3f}  median {q(0.5):+.3f}  "
            f"p5 {q(0.05):+.3f}  p95 {q(0.95):+.3f}  min {a[0]:+.3f}  max {a[-1]:+.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fleet", required=True, help="generated fleet dir (truth files)")
    ap.add_argument("ref")
    ap.add_argument("others", nargs="+")
    args = ap.parse_args()
    runs = {db: load(db) for db in [args.ref] + args.others}
    ref = runs[args.ref]
    for db, run in runs.items():
        err_t, err_c, speed, within = [], [], [], 0
        for (record, scene), (ten, comp, err) in run.items():
            t = truth(args.fleet, record).get(scene)
            if t is None:
                continue
            et = 100.0 * (ten - t[0]) / t[0]
            ec = 100.0 * (comp - t[1]) / t[1]
            err_t.append(et)
            err_c.append(ec)
            speed.append(err)
            within += abs(et) <= 15.0 and abs(ec) <= 15.0
        print(f"{db}: against the truth ({within}/{len(err_t)} scenes with both peaks within 15 %)")
        print(f"  tensile peak error %      {summary(err_t)}")
        print(f"  compressive peak error %  {summary(err_c)}")
        print(f"  mean speed error km/h     {summary(speed)}")
        if db == args.ref:
            continue
        dt, dc, ds = [], [], []
        for key, (ten, comp, err) in run.items():
            if key not in ref:
                continue
            r = ref[key]
            dt.append(100.0 * (ten - r[0]) / abs(r[0]))
            dc.append(100.0 * (comp - r[1]) / abs(r[1]))
            ds.append(err - r[2])
        print(f"  against {args.ref}:")
        print(f"    tensile peak change %      {summary(dt)}")
        print(f"    compressive peak change %  {summary(dc)}")
        print(f"    mean speed error change    {summary(ds)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
