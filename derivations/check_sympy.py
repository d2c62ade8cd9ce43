"""Independent symbolic check of derivations/*.toml (not run by cargo test; provenance only).

Integrates the paper's eq. 9, M_j(s, e) = ∫0^le m2 (∂r/∂Q_s)·(∂r/∂Q_e) dx, symbolically with SymPy
from the SPEC §1 kinematics written in the base frame (H01·H12 of the paper's appendix, read as
SPEC §1 says), then for every table entry
  - asserts that the `corrected` closed form equals it identically (any α0, β0), and
  - reports the status of the `paper` formula at α0 = β0 = 0 (match / mismatch / not-given).

Run: python3 derivations/check_sympy.py   (SymPy ≥ 1.12, Python ≥ 3.11 for tomllib)
"""
import pathlib
import tomllib

import sympy as sp

m2, le, j, L1, L2, d1, d2, th1, th2, a0, b0, x = sp.symbols(
    "m2 le j L1 L2 d1 d2 theta1 theta2 alpha0 beta0 x", real=True)
ua, ub, uc, ud = sp.symbols("ua ub uc ud", real=True)
xi = x / le
N = [1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
     le * (xi**3 - xi**2)]
w = N[0] * ua + N[1] * ub + N[2] * uc + N[3] * ud


def element_matrix(conf):
    """M_j of eq. 9 for configuration `conf` ("PR", "RP", "RR", "PP"), 6×6 over Q_jg."""
    if conf[0] == "P":
        q1, phi1 = d1, a0
        origin = sp.Matrix([L1 * sp.cos(a0), L1 * sp.sin(a0) + d1])
    else:
        q1, phi1 = th1, th1
        origin = L1 * sp.Matrix([sp.cos(th1), sp.sin(th1)])
    if conf[1] == "R":
        q2, phi, X = th2, phi1 + th2, (j - 1) * le + x
    else:
        q2, phi, X = d2, phi1 + b0, (j - 1) * le + x - L2 + d2
    rot = sp.Matrix([[sp.cos(phi), -sp.sin(phi)], [sp.sin(phi), sp.cos(phi)]])
    r = origin + rot * sp.Matrix([X, w])
    jac = [r.diff(q) for q in (q1, q2, ua, ub, uc, ud)]
    m = sp.zeros(6, 6)
    for s in range(6):
        for e in range(s, 6):
            integrand = sp.expand((jac[s].T * jac[e])[0])
            v = sp.trigsimp(sp.expand(m2 * sp.integrate(integrand, (x, 0, le))))
            m[s, e] = m[e, s] = v
    return m


NS = dict(m2=m2, le=le, j=j, L1=L1, L2=L2, d2=d2, theta2=th2, alpha0=a0, beta0=b0,
          ua=ua, ub=ub, uc=uc, ud=ud, sin=sp.sin, cos=sp.cos)


def parse(src):
    """The formula language of the tables, as SymPy."""
    for k, v in (("u{2j-1}", "ua"), ("u{2j+1}", "uc"), ("u{2j+2}", "ud"), ("u{2j}", "ub"),
                 ("^", "**")):
        src = src.replace(k, v)
    return sp.sympify(src, locals=NS, rational=True)


def is_zero(e):
    return sp.simplify(sp.expand_trig(sp.expand(e))) == 0


def main():
    here = pathlib.Path(__file__).parent
    mats = {c: element_matrix(c) for c in ("PR", "RP", "RR", "PP")}
    counts = {}
    for block in ("base", "RR", "RP", "PR", "PP"):
        table = tomllib.loads((here / f"{block}.toml").read_text())
        by_name = {e["name"]: e for e in table["entry"]}
        for e in table["entry"]:
            s, c = int(e["name"][-2]), int(e["name"][-1])
            src = by_name[e["same_as"]] if "same_as" in e else e
            refs = ([mats[k][s + 1, c + 1] for k in mats] if block == "base"
                    else [mats[block][s - 1, c - 1]])
            corrected = parse(src["corrected"])
            for ref in refs:
                assert is_zero(corrected - ref), (e["name"], corrected, ref)
            if "paper" in src:
                at0 = {a0: 0, b0: 0}
                ok = all(is_zero((parse(src["paper"]) - ref).subs(at0)) for ref in refs)
                status = "match" if ok else "mismatch"
            else:
                status = "not-given"
            counts[status] = counts.get(status, 0) + 1
            print(f"{e['name']:9s} {status}")
    print(counts)


if __name__ == "__main__":
    main()
