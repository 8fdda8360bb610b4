"""How far behind the run the web viewer is: for each screenshot latency.mjs took, the time
cursor's label ("+NN.NNNs", bottom left of the timeline) and the wall clock latency.mjs draws
into the same frame, both read by Debian's tesseract-ocr from cropped, enlarged, grey,
thresholded boxes (imagemagick's convert), against the run's simulated time at that wall
clock, from `serve --report`'s JSON lines (unix_s, sim_time_s), interpolated.

Of the shots at one offset the first that reads cleanly counts: a label with its decimals, a
clock within the screenshot's own time, and a viewer not ahead of the run by more than a wall
second (which would be a misreading). Prints one JSON line per offset: how far behind, in
simulated seconds and in wall seconds (the simulated ones over the time scale); exits 1 if an
offset is more than MAX_WALL_S wall seconds behind, or if no shot at it reads cleanly.
Usage: python3 latency.py SERVE_LOG SHOTS.jsonl SCALE MAX_WALL_S
"""
import json
import re
import subprocess
import sys

# The label's box in the strip latency.mjs takes (x 0-700, y 740-790 of the 1600x1000 page with
# the blueprint of app/src/rerun_log/blueprint.rs, side panels folded).
CROP = "200x26+255+12"


# The wall clock's box in the same strip.
CLOCK_CROP = "200x34+478+6"


def ocr(png, box, name):
    crop = png[:-4] + f"-{name}.png"
    subprocess.run(
        ["convert", png, "-crop", box, "+repage", "-resize", "400%", "-colorspace", "Gray",
         "-threshold", "60%", crop],
        check=True,
    )
    return subprocess.run(
        ["tesseract", crop, "-", "--psm", "7"], capture_output=True, text=True, check=True
    ).stdout.strip()


def clock_seconds(png):
    text = ocr(png, CLOCK_CROP, "clock")
    m = re.fullmatch(r"\d{10}\.\d{2}", text.replace(" ", ""))
    return (float(m.group(0)) if m else None), text


def label_seconds(png):
    text = ocr(png, CROP, "label")
    m = re.fullmatch(r"\+(?:(\d+)m\s*)?(\d+\.\d+)s", text.replace(" ", ""))
    if not m:
        return None, text
    minutes = int(m.group(1) or 0)
    return minutes * 60 + float(m.group(2)), text


def sim_at(reports, unix):
    """The run's simulated time at `unix`, interpolated between the reports around it."""
    before = [r for r in reports if r["unix_s"] <= unix]
    after = [r for r in reports if r["unix_s"] > unix]
    if not before:
        return None
    a = before[-1]
    if not after:
        # Past the last report: on at the pace of the last two.
        if len(before) < 2:
            return None
        z = before[-2]
        rate = (a["sim_time_s"] - z["sim_time_s"]) / (a["unix_s"] - z["unix_s"])
        return a["sim_time_s"] + (unix - a["unix_s"]) * rate
    b = after[0]
    f = (unix - a["unix_s"]) / (b["unix_s"] - a["unix_s"])
    return a["sim_time_s"] + f * (b["sim_time_s"] - a["sim_time_s"])


def main():
    log, shots = sys.argv[1], sys.argv[2]
    scale, max_s = float(sys.argv[3]), float(sys.argv[4])
    reports = []
    for line in open(log):
        line = line.strip()
        if line.startswith("{"):
            r = json.loads(line)
            if "unix_s" in r:
                reports.append(r)
    ok = True
    by_offset = {}
    for line in open(shots):
        s = json.loads(line)
        by_offset.setdefault(s["offset"], []).append(s)
    for offset, tries in by_offset.items():
        out = read_offset(reports, tries, scale, max_s)
        ok &= out["ok"]
        print(json.dumps(out))
    ok &= len(by_offset) > 0
    sys.exit(0 if ok else 1)


def read_offset(reports, tries, scale, max_s):
    """The first shot of an offset that reads cleanly, judged; else the last, marked unread."""
    out = None
    for s in tries:
        shown, text = label_seconds(s["file"])
        clock, clock_text = clock_seconds(s["file"])
        ok_clock = clock is not None and s["start"] - 1 <= clock <= s["end"] + 1
        run_at = sim_at(reports, clock) if ok_clock else None
        out = {
            "offset_s": s["offset"],
            "label": text,
            "viewer_s": shown,
            "clock": clock_text,
            "run_s_at_frame": run_at,
            "screenshot_s": round(s["end"] - s["start"], 2),
        }
        # A viewer ahead of the run by more than a wall second is a misreading.
        if shown is None or run_at is None or shown > run_at + 1.0 * scale:
            out["ok"] = False
            out["read"] = False
            continue
        out["behind_s"] = round(run_at - shown, 3)
        out["behind_wall_s"] = round((run_at - shown) / scale, 3)
        out["ok"] = (run_at - shown) / scale <= max_s
        return out
    return out


if __name__ == "__main__":
    main()
