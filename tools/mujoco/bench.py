#!/usr/bin/env python3
"""Plant steps per second: MuJoCo 4.0.1 on the contourlab arm (arm.xml) against contourlab's
plant, side by side on this machine.

    pip install mujoco==4.0.1
    python3 tools/mujoco/bench.py [--contourlab target/release/contourlab] [--repeats 5]

MuJoCo's figure comes from `mujoco.rollout` (the loop runs in C, no Python per step): 150 s at
dt 1 ms under a constant joint torque that presses the tool into the corner between the box and
the cylinder (two contacts for nearly the whole run). contourlab's comes from
`contourlab bench --json` (`plant_steps_per_s`: one 1 ms plant step, however it is integrated,
10 s into tracking the thesis workpiece). Both are medians over the repeats.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

try:
    import mujoco
    from mujoco import rollout
except ImportError:
    sys.exit("bench.py: needs MuJoCo: pip install mujoco==4.0.1")

HERE = os.path.dirname(os.path.abspath(__file__))
STEPS = 150_000  # 150 s at 1 ms


def mujoco_steps_per_s(repeats):
    model = mujoco.MjModel.from_xml_path(os.path.join(HERE, "arm.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # The joint torque of a 20 N push from the tool toward the box-cylinder corner, at home.
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacGeom(model, data, jac, None, model.geom("tool").id)
    tau = jac.T @ (np.array([-1.0, 1.0, 0.0]) / np.sqrt(2.0) * 20.0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    control = np.tile(tau, (1, STEPS, 1))
    # Check the scene does what it says: both contacts are there at the end.
    check = mujoco.MjData(model)
    check.ctrl[:] = tau
    for _ in range(3000):
        mujoco.mj_step(model, check)
    names = sorted(
        {model.geom(c.geom2).name for c in check.contact[: check.ncon]}
        | {model.geom(c.geom1).name for c in check.contact[: check.ncon]}
    )
    if names != ["box", "cylinder", "tool"]:
        sys.exit(f"bench.py: the tool is not in the corner after 3 s (contacts {names})")
    walls = []
    with rollout.Rollout(nthread=0) as r:
        for _ in range(repeats + 1):  # the first call warms up
            t0 = time.perf_counter()
            r.rollout(model, data, state[None, :], control, nstep=STEPS)
            walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls[1:])
    return STEPS / wall, wall


def contourlab_bench(exe, repeats):
    out = subprocess.run(
        [exe, "bench", "--json", "--repeats", str(repeats)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--contourlab", default="target/release/contourlab")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    mj, wall = mujoco_steps_per_s(a.repeats)
    print(f"MuJoCo {mujoco.__version__}: {mj / 1e3:8.0f} k steps/s "
          f"({1e6 / mj:.2f} us per 1 ms step; 150 s in {wall * 1e3:.0f} ms)")
    if not os.path.exists(a.contourlab):
        print(f"no contourlab at {a.contourlab}: cargo build --release, or --contourlab PATH")
        return
    b = contourlab_bench(a.contourlab, a.repeats)
    cl = b["plant_steps_per_s"]
    share = b.get("midpoint_share", 0.0)
    print(f"contourlab: {cl / 1e3:8.0f} k steps/s ({1e6 / cl:.2f} us per 1 ms step; "
          f"{share * 100:.0f}% one midpoint step, the rest {b['substeps_per_tick']} substeps); "
          f"150 s run in {b['wall_s'] * 1e3:.0f} ms")
    print(f"ratio: {cl / mj:.1f}x")
    print(json.dumps({"mujoco_steps_per_s": mj, "contourlab_plant_steps_per_s": cl,
                      "ratio": cl / mj}))


if __name__ == "__main__":
    main()
