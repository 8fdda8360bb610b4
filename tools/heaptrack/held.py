#!/usr/bin/env python3
"""What a heaptrack trace shows was allocated between two moments and still held at the second,
by call stack: the source of a step in a process's memory.

    heaptrack -o /tmp/soak target/debug/contourlab soak --minutes 7 --seed 3 --no-viewer
    python3 tools/heaptrack/held.py /tmp/soak.zst 298 330 [TOP]

Reads heaptrack's own (interpreted, zstd-compressed) trace: `+`/`-` lines allocate and free
one allocation of a size and stack (`a` lines), `c` lines the time in ms since the start.
Prints the net bytes held more at T1 than at T0, then the TOP (default 6) stacks that hold the
most of it, allocator frames left out. Needs `zstd` on PATH.
"""
import collections
import subprocess
import sys

SKIP = ("raw_vec", "alloc::", "RawVec", "hashbrown::raw", "Allocator", "_alloc")


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    path, t0_ms, t1_ms = sys.argv[1], float(sys.argv[2]) * 1e3, float(sys.argv[3]) * 1e3
    top = int(sys.argv[4]) if len(sys.argv) > 4 else 6
    strings, ips, traces, allocs = [None], [None], [None], []
    count = collections.Counter()
    snap0 = snap1 = None
    lines = subprocess.Popen(["zstd", "-dc", path], stdout=subprocess.PIPE, text=True).stdout
    for line in lines:
        c = line[0]
        if c == "+":
            count[int(line[2:], 16)] += 1
        elif c == "-":
            count[int(line[2:], 16)] -= 1
        elif c == "c":
            t = int(line[2:], 16)
            if snap0 is None and t >= t0_ms:
                snap0 = dict(count)
            if snap1 is None and t >= t1_ms:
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
    print(f"held more at {t1_ms / 1e3:g} s than at {t0_ms / 1e3:g} s: {sum(held.values()) / 1e6:.3f} MB")
    for trace, nbytes in held.most_common(top):
        print(f"{nbytes / 1e6:8.3f} MB")
        frames = 0
        while trace and frames < 8:
            ip, trace = traces[trace]
            entry = ips[ip]
            name = strings[entry[2]] if len(entry) > 2 else hex(entry[0])
            if not any(s in name for s in SKIP):
                print("           ", name[:110])
                frames += 1


if __name__ == "__main__":
    main()
