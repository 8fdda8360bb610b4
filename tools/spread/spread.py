#!/usr/bin/env python3
"""How far a changed plant moves the results of Section 3.3, in units of the seed-to-seed spread.

Runs the twelve shipped presets on seeds 1-8 (`contourlab run --json`) with a reference
(binary, rig) and with one or more candidates, and prints, over every numeric metric of every
preset, |mean(candidate) - mean(reference)| / sd(reference, over the seeds): the median, how
many metrics are more than one and two spreads away, and the worst few. Binary metrics (a
safety stop, the end reached) and metrics with no spread count as `inf` when they differ.

    python3 tools/spread/spread.py --ref BIN[:RIG] --cand BIN[:RIG] [--cand ...] [--seeds 1-8]

BIN is a contourlab binary; RIG a rig file (default: the one the binary ships). Results are
cached per (binary, rig) in $TMPDIR/contourlab-spread, keyed by the files' sizes and times.
"""
import argparse, concurrent.futures as cf, hashlib, json, os, statistics, subprocess, tempfile

PRESETS = ["table-3.2-p-dob", "table-3.2-dynamics-pi", "table-3.2-conventional-pi",
           "3.3.1-cutoff-3hz", "3.3.1-cutoff-6hz", "3.3.2-dob-150", "3.3.2-dob-200",
           "3.3.2-dob-225", "3.3.3-ktheta-0.005", "3.3.3-ktheta-0.01", "3.3.5-20n",
           "3.3.5-20n-20mm-s"]


def seeds_of(text):
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def run(binary, rig, preset, seed):
    cmd = [binary, "run", "--preset", preset, "--seed", str(seed), "--json"]
    if rig:
        cmd += ["--rig", rig]
    m = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)["metrics"]
    out = {k: float(v) for k, v in m.items()
           if isinstance(v, (int, float)) and not isinstance(v, bool)}
    out["safety_stop"] = 1.0 if m.get("safety_stop") else 0.0
    out["end_reached"] = 1.0 if m.get("end_reached") else 0.0
    return out


def collect(spec, seeds, jobs):
    binary, _, rig = spec.partition(":")
    key = hashlib.sha1(json.dumps([
        [os.path.abspath(p), os.path.getsize(p), os.path.getmtime(p)] for p in [binary, rig] if p
    ] + [seeds]).encode()).hexdigest()[:16]
    cache_dir = os.path.join(tempfile.gettempdir(), "contourlab-spread")
    os.makedirs(cache_dir, exist_ok=True)
    cache = os.path.join(cache_dir, key + ".json")
    if os.path.exists(cache):
        with open(cache) as f:
            return json.load(f)
    with cf.ThreadPoolExecutor(jobs) as ex:
        futs = {(p, s): ex.submit(run, binary, rig, p, s) for p in PRESETS for s in seeds}
        res = {p: [futs[(p, s)].result() for s in seeds] for p in PRESETS}
    with open(cache, "w") as f:
        json.dump(res, f)
    return res


def compare(ref, cand, label):
    zs, rows = [], []
    for p in PRESETS:
        for k in ref[p][0]:
            if any(k not in r for r in ref[p] + cand[p]):
                rows.append((float("inf"), p, k, None, None, None))
                continue
            a = [r[k] for r in ref[p]]
            b = [r[k] for r in cand[p]]
            sd, d = statistics.stdev(a), statistics.mean(b) - statistics.mean(a)
            if sd == 0:
                if d != 0:
                    rows.append((float("inf"), p, k, statistics.mean(a), statistics.mean(b), sd))
                continue
            zs.append(abs(d) / sd)
            rows.append((abs(d) / sd, p, k, statistics.mean(a), statistics.mean(b), sd))
    rows.sort(key=lambda w: -w[0])
    print(f"{label}: {len(zs)} metrics with a spread, median |dmean|/sd {statistics.median(zs):.2f}, "
          f"> 1 sd: {sum(z > 1 for z in zs)}, > 2 sd: {sum(z > 2 for z in zs)}, "
          f"differing with no spread: {sum(r[0] == float('inf') for r in rows)}")
    for z, p, k, a, b, sd in rows[:8]:
        if a is None:
            print(f"   {'inf':>6}  {p:28s} {k:36s} missing in one")
        else:
            print(f"   {z:6.2f}  {p:28s} {k:36s} ref {a:.4g}  cand {b:.4g}  sd {sd:.3g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", required=True, help="BIN[:RIG] of the reference")
    ap.add_argument("--cand", action="append", required=True, help="BIN[:RIG] of a candidate")
    ap.add_argument("--seeds", default="1-8")
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    args = ap.parse_args()
    seeds = seeds_of(args.seeds)
    ref = collect(args.ref, seeds, args.jobs)
    for c in args.cand:
        compare(ref, collect(c, seeds, args.jobs), c)


if __name__ == "__main__":
    main()
