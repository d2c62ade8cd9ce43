#!/usr/bin/env python3
"""Compares the CSV outputs of two flexlink binaries on every scene of golden/scenes, value by
value to the last bit (the text may differ, the f64 it reads back to may not): the check that a
refactoring leaves the physics unchanged.

    python3 tools/compare_builds.py OLD_BINARY NEW_BINARY [--horizon]

Runs `rigid`, `simulate`, `simulate` under a zero `[drive]` (the scene with `[drive] f1 = "0",
f2 = "0"` appended where it has none) and `inverse --solver bisection` on every scene (with
--horizon: `inverse --solver horizon` on the top-level scenes, about a minute each pair). A table that
one binary writes and the other does not, or whose header, row count or any value differs, is
printed; the last line counts the tables compared and those that differ. Exit code 1 if any
differ.
"""
import argparse, csv, glob, os, struct, subprocess, sys, tempfile


def table(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in row] for row in rows[1:]]


def bits(x):
    return struct.pack("d", x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--horizon", action="store_true")
    args = ap.parse_args()
    os.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    scenes = sorted(glob.glob("golden/scenes/*.toml") + glob.glob("golden/scenes/*/*.toml"))
    runs = [("rigid", []), ("simulate", []), ("simulate-zero-drive", []),
            ("inverse", ["--solver", "bisection"])]
    if args.horizon:
        runs = [("inverse", ["--solver", "horizon"])]
        scenes = [s for s in scenes if s.count("/") == 2]
    compared = differ = 0
    with tempfile.TemporaryDirectory() as tmp:
        for scene in scenes:
            for cmd, extra in runs:
                path = scene
                if cmd == "simulate-zero-drive":
                    text = open(scene).read()
                    if "[drive]" in text:
                        continue
                    path = os.path.join(tmp, "zero_drive.toml")
                    open(path, "w").write(text + '\n[drive]\nf1 = "0"\nf2 = "0"\n')
                outs = [os.path.join(tmp, "old.csv"), os.path.join(tmp, "new.csv")]
                for binary, out in zip([args.old, args.new], outs):
                    if os.path.exists(out):
                        os.remove(out)
                    subprocess.run([binary, cmd.split("-")[0], path, "-o", out] + extra,
                                   capture_output=True)
                written = [os.path.exists(o) for o in outs]
                if not any(written):
                    continue
                compared += 1
                if not all(written):
                    differ += 1
                    print(f"{scene} {cmd}: written by {'old' if written[0] else 'new'} only")
                    continue
                (h1, a), (h2, b) = table(outs[0]), table(outs[1])
                values = sum(bits(x) != bits(y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
                if h1 != h2 or len(a) != len(b) or values:
                    differ += 1
                    print(f"{scene} {cmd}: rows {len(a)} vs {len(b)}, header "
                          f"{'same' if h1 == h2 else 'differs'}, {values} values differ")
    print(f"{compared} tables compared, {differ} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
