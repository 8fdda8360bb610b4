"""Says whether a screenshot of contourlab's web viewer shows the workspace and the plots.

The screenshot is of a 1600x1000 page with the blueprint of app/src/rerun_log/blueprint.rs
(side panels folded): the workspace view on the upper left, the plots in the right half.
The workspace must show the workpiece's grey edge (170, 170, 170) and coloured geometry (the
tool's yellow outline, the joints, the arrows); the plot column must show coloured lines.
Rerun's own interface is grey and white, so coloured (saturated) pixels there are the data.
Exit 0 if both drew, 1 saying what is missing. Usage: python3 judge.py SHOT.png
"""
import sys
from PIL import Image


def saturated(p):
    return max(p) - min(p) >= 60 and max(p) >= 90


def main():
    img = Image.open(sys.argv[1]).convert("RGB")
    w, h = img.size
    px = img.load()

    def scan(box, test):
        x0, y0, x1, y1 = (int(box[0] * w), int(box[1] * h), int(box[2] * w), int(box[3] * h))
        return sum(1 for y in range(y0, y1, 2) for x in range(x0, x1, 2) if test(px[x, y]))

    workspace = (0.02, 0.08, 0.48, 0.45)
    plots = (0.55, 0.08, 0.98, 0.72)
    grey = scan(workspace, lambda p: all(abs(c - 170) <= 14 for c in p))
    # The tool's outline (240, 220, 60) and the joints (230, 160, 30): yellow to orange.
    geometry = scan(workspace, lambda p: p[0] >= 180 and p[1] >= 130 and p[2] <= 120)
    lines = scan(plots, saturated)
    print(f"workspace: workpiece-grey pixels {grey}, coloured pixels {geometry}; plots: coloured pixels {lines}")
    missing = []
    if grey < 60:
        missing.append("the workpiece")
    if geometry < 10:
        missing.append("the arm and tool")
    if lines < 800:
        missing.append("the plots")
    if missing:
        print("not drawn: " + ", ".join(missing))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
