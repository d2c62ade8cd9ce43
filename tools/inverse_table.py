#!/usr/bin/env python3
"""Runs the paper's inverse algorithm on variants of the Table 2 scenes and prints the table
of docs/paper-algorithm.md (stop time, max |w_tip|, max |slope|, max |q - q_rigid|, failed steps, forward
integrations, wall time, cause).

    python3 tools/inverse_table.py [--flexlink target/release/flexlink]
"""
import argparse, csv, json, os, re, subprocess, tempfile

VARIANTS = [
    ("C_PR", "cpr.toml", "paper settings (m = 400, ε = 1e-6, κ = 3)", []),
    ("C_PR", "cpr.toml", "m = 100", [("steps = 400", "steps = 100")]),
    ("C_PR", "cpr.toml", "m = 1600", [("steps = 400", "steps = 1600")]),
    ("C_PR", "cpr.toml", "ε = 1e-4", [("epsilon = 1e-6", "epsilon = 1e-4")]),
    ("C_PR", "cpr.toml", "κ = 10", [("kappa = 3", "kappa = 10")]),
    ("C_PR", "cpr.toml", "no damping", "nodamp"),
    ("C_PR", "cpr.toml", "step 4 = rigid-ik", [("[solver]", '[solver]\nstep4 = "rigid-ik"')]),
    ("C_RP", "crp.toml", "paper settings (m = 600)", []),
    ("C_RP", "crp.toml", "m = 100", [("steps = 600", "steps = 100")]),
    ("C_RP", "crp.toml", "m = 1600", [("steps = 600", "steps = 1600")]),
    ("C_RP", "crp.toml", "ε = 1e-4", [("epsilon = 1e-6", "epsilon = 1e-4")]),
    ("C_RP", "crp.toml", "κ = 10", [("kappa = 3", "kappa = 10")]),
    ("C_RP", "crp.toml", "no damping", "nodamp"),
    ("C_RP", "crp.toml", "step 4 = rigid-ik", [("[solver]", '[solver]\nstep4 = "rigid-ik"')]),
]


def variant_text(text, edits):
    if edits == "nodamp":
        return re.sub(r"\[damping\][^\[]*", "", text)
    for a, b in edits:
        assert a in text, (a, text)
        text = text.replace(a, b, 1)
    return text


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flexlink", default="target/release/flexlink")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    print("| scene | variant | stopped at t \\[s\\] | max \\|w_tip\\| \\[m\\] | max \\|slope\\| \\[rad\\] | max \\|Δq\\| | failed | integrations | wall \\[s\\] | cause |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, file, label, edits in VARIANTS:
            text = open(os.path.join(root, "golden/scenes", file)).read()
            scene = os.path.join(tmp, file)
            open(scene, "w").write(variant_text(text, edits))
            out = os.path.join(tmp, "out.csv")
            p = subprocess.run([args.flexlink, "inverse", scene, "--solver", "bisection",
                                "--json", "-o", out], capture_output=True, text=True)
            rows = list(csv.DictReader(open(out)))
            f = lambda k: max(abs(float(r[k])) for r in rows)
            dq = max(max(abs(float(r["q1"]) - float(r["q1_rigid"])),
                         abs(float(r["q2"]) - float(r["q2_rigid"]))) for r in rows)
            summ = json.loads(p.stdout.strip().splitlines()[-1])
            failed = summ["failed_steps"]
            integ = summ["forward_integrations"]
            wall = f"{summ['wall_s']:.3f}"
            err = p.stderr.strip().splitlines()[-1] if p.returncode else ""
            cause = ("deflection > L2" if "diverged" in err else
                     "tip left the path" if "left the path" in err else
                     "hub ran out of link" if "out of link" in err else
                     err.split(": ")[-1] if err else "completed")
            print(f"| {name} | {label} | {float(rows[-1]['t']):g} | {f('w_tip'):.3g} | "
                  f"{f('slope_tip'):.3g} | {dq:.3g} | {failed} | {integ} | {wall} | {cause} |")


if __name__ == "__main__":
    main()
