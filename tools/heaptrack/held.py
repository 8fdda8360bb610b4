#!/usr/bin/env python3
"""What a heaptrack trace shows was allocated between two moments and still held at the second,
by call stack: the source of a step in a process's memory.

    heaptrack -o /tmp/soak target/debug/contourlab soak --minutes 7 --seed 3 --no-viewer
    python3 tools/heaptrack/held.py /tmp/soak.zst 298 330 [TOP]
    python3 tools/heaptrack/held.py --peak /tmp/soak.zst 300 320 [TOP]

Reads heaptrack's own (interpreted, zstd-compressed) trace: `+`/`-` lines allocate and free
one allocation of a size and stack (`a` lines), `c` lines the time in ms since the start.
Prints the net bytes held more at T1 than at T0, then the TOP (default 6) stacks that hold the
most of it, allocator frames left out. With `--peak`, the moment between T0 and T1 when the live
heap was largest instead of T1: what a peak that was freed again held, and how much of it the
`.rrd`'s logger (`RrdSink` and `RerunLogger::push` on the stack). Needs `zstd` on PATH.
"""
import collections
import subprocess
import sys

SKIP = ("raw_vec", "alloc::", "RawVec", "hashbrown::raw", "Allocator", "_alloc")


def main():
    args = sys.argv[1:]
    peak = bool(args) and args[0] == "--peak"
    if peak:
        args = args[1:]
    if len(args) < 3:
        sys.exit(__doc__)
    path, t0_ms, t1_ms = args[0], float(args[1]) * 1e3, float(args[2]) * 1e3
    top = int(args[3]) if len(args) > 3 else 6
    strings, ips, traces, allocs = [None], [None], [None], []
    count = collections.Counter()
    snap0 = snap1 = None
    live = base = 0
    largest, largest_ms, within, now_ms = -1, None, False, 0
    lines = subprocess.Popen(["zstd", "-dc", path], stdout=subprocess.PIPE, text=True).stdout
    for line in lines:
        c = line[0]
        if c == "+":
            k = int(line[2:], 16)
            count[k] += 1
            live += allocs[k][0]
            if peak and within and live > largest:
                largest, largest_ms, snap1 = live, now_ms, dict(count)
        elif c == "-":
            k = int(line[2:], 16)
            count[k] -= 1
            live -= allocs[k][0]
        elif c == "c":
            now_ms = int(line[2:], 16)
            if snap0 is None and now_ms >= t0_ms:
                snap0, base, within = dict(count), live, True
            if now_ms >= t1_ms:
                within = False
                if not peak and snap1 is None:
                    snap1 = dict(count)
        elif c == "a":
            p = line.split()
            allocs.append((int(p[1], 16), int(p[2], 16)))
        elif c == "s":
            rest = line[2:].rstrip("\n")
            strings.append(rest.split(" ", 1)[1] if " " in rest else "")
        elif c == "i":
            ips.append([int(x, 16) for x in line.split()[1:]])
        elif c == "t":
            p = line.split()
            traces.append((int(p[1], 16), int(p[2], 16)))
    if snap0 is None or snap1 is None:
        sys.exit(f"{path}: the trace does not reach {t1_ms / 1e3} s")
    held = collections.Counter()
    for k in set(snap0) | set(snap1):
        n = snap1.get(k, 0) - snap0.get(k, 0)
        if n:
            size, trace = allocs[k]
            held[trace] += n * size

    def names(trace):
        while trace:
            ip, trace = traces[trace]
            entry = ips[ip]
            yield strings[entry[2]] if len(entry) > 2 else hex(entry[0])

    if peak:
        print(
            f"live heap {base / 1e6:.3f} MB at {t0_ms / 1e3:g} s, largest {largest / 1e6:.3f} MB "
            f"at {largest_ms / 1e3:.3f} s: {sum(held.values()) / 1e6:.3f} MB more"
        )
        rrd = sum(
            nbytes
            for trace, nbytes in held.items()
            if any("RrdSink" in n for n in names(trace))
            and any("RerunLogger::push" in n for n in names(trace))
        )
        print(f"of it under the .rrd's RerunLogger::push: {rrd / 1e6:.3f} MB")
    else:
        print(
            f"held more at {t1_ms / 1e3:g} s than at {t0_ms / 1e3:g} s: "
            f"{sum(held.values()) / 1e6:.3f} MB"
        )
    for trace, nbytes in held.most_common(top):
        print(f"{nbytes / 1e6:8.3f} MB")
        shown = [n for n in names(trace) if not any(s in n for s in SKIP)][:8]
        for name in shown:
            print("           ", name[:110])


if __name__ == "__main__":
    main()
