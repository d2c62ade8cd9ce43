#!/usr/bin/env python3
"""The file-level import graph of src/: which file names which, and every loop in it.

A file A imports a file B when A names an item of B's module by path: `use crate::x::y`,
`crate::x::y::f(..)` in code, `super::..`, `self::..`, or a bare `child::..` of a submodule it
declares. Paths resolve to the deepest module file that exists
(`crate::model::aligned::domain::f` → src/model/aligned/domain.rs, `crate::model::Model` →
src/model/mod.rs, which re-exports it). A `mod child;` declaration alone is containment, not an
import; `super::` inside an inline `mod tests { … }` is the file's own module. Comments and
string literals are ignored.

    python3 tools/imports.py            # loops (strongly connected components) and scene users
    python3 tools/imports.py --edges    # every edge
    python3 tools/imports.py --layers   # files in dependency order (ground floor first)
    python3 tools/imports.py --src DIR  # another checkout's src/

Exit status 1 when a loop exists or a ground-floor folder names the scene module.
"""

import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"
if "--src" in sys.argv:
    SRC = Path(sys.argv[sys.argv.index("--src") + 1]).resolve()

# Folders and files that must never name `crate::scene` (issue 26, point 1).
NO_SCENE = (
    "model/", "beam/", "kinematics.rs", "boundary.rs", "dynamics/", "integrate/", "simulate/",
    "rigid/", "inverse/", "modes.rs", "trajectory.rs", "robot.rs", "energy.rs", "ad.rs",
)


def strip(text):
    """Remove comments, string and char literals (keeps line structure)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            seg = text[i:(n if j < 0 else j + 2)]
            out.append("\n" * seg.count("\n"))
            i = n if j < 0 else j + 2
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not text[i - 1].isalnum()):
            m = re.match(r'r(#*)"', text[i:])
            close = '"' + m.group(1)
            j = text.find(close, i + len(m.group(0)))
            seg = text[i:(n if j < 0 else j + len(close))]
            out.append('""' + "\n" * seg.count("\n"))
            i = n if j < 0 else j + len(close)
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            seg = text[i:j + 1]
            out.append('""' + "\n" * seg.count("\n"))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]):
            m = re.match(r"'(\\.|[^\\'])'", text[i:i + 4])
            out.append("' '")
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_of(path):
    """src/a/b.rs → ['a', 'b']; src/a/mod.rs → ['a']; src/lib.rs → []."""
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return parts


def file_of(modpath, files):
    """The deepest existing module file for a module path (list of names)."""
    for k in range(len(modpath), -1, -1):
        p = modpath[:k]
        for cand in (SRC.joinpath(*p).with_suffix(".rs") if p else SRC / "lib.rs",
                     SRC.joinpath(*p, "mod.rs") if p else SRC / "lib.rs"):
            if cand in files:
                return cand
    return SRC / "lib.rs"


def expand(tree):
    tree = tree.strip()
    if not tree:
        return []
    depth, brace = 0, -1
    for i, c in enumerate(tree):
        if c == "{":
            if depth == 0:
                brace = i
            depth += 1
        elif c == "}":
            depth -= 1
    if brace < 0:
        seg = tree.split(" as ")[0].strip()
        return [[s for s in seg.split("::") if s]]
    prefix = [s for s in tree[:brace].rstrip(":").split("::") if s]
    inner = tree[brace + 1:tree.rfind("}")]
    parts, depth, cur = [], 0, ""
    for c in inner:
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += c == "{"
        depth -= c == "}"
        cur += c
    parts.append(cur)
    out = []
    for p in parts:
        for sub in expand(p):
            out.append(prefix + ([] if sub == ["self"] else sub))
    return out


def inline_mods(code):
    """(start, end) character ranges of the inline `mod name { … }` blocks of a file."""
    out = []
    for m in re.finditer(r"\bmod\s+\w+\s*\{", code):
        depth, i = 0, m.end() - 1
        while i < len(code):
            depth += code[i] == "{"
            depth -= code[i] == "}"
            if depth == 0:
                break
            i += 1
        out.append((m.start(), i))
    return out


def resolve(segs, here, children, depth=0):
    """Absolute module path of a `use`/inline path written in module `here` (inside `depth`
    inline modules), or None if external."""
    if not segs:
        return None
    if segs[0] == "super" and depth > 0:
        segs = ["self"] + segs[1:] if depth == 1 else segs[1:]
        if depth > 2:
            return None
    head = segs[0]
    if head == "crate":
        return segs[1:]
    if head == "super":
        base = list(here)
        while segs and segs[0] == "super":
            base = base[:-1]
            segs = segs[1:]
        return base + segs
    if head == "self":
        return list(here) + segs[1:]
    if head in children:
        return list(here) + segs
    return None


def graph():
    files = set(SRC.rglob("*.rs"))
    edges = {f: set() for f in files}
    for f in sorted(files):
        code = strip(f.read_text())
        here = module_of(f)
        children = set(re.findall(r"\bmod\s+(\w+)\s*;", code))
        blocks = inline_mods(code)

        def depth(pos):
            return sum(a <= pos <= b for a, b in blocks)

        paths = []
        for m in re.finditer(r"\buse\s+([^;]+);", code):
            for p in expand(m.group(1).replace("\n", " ").strip()):
                paths.append((p, depth(m.start())))
        no_use = re.sub(r"\buse\s+[^;]+;", lambda m: " " * len(m.group(0)), code)
        for m in re.finditer(r"\b((?:crate|super|self)(?:::\w+)+)", no_use):
            paths.append((m.group(1).split("::"), depth(m.start())))
        for child in children:
            for m in re.finditer(r"(?<![:\w])" + child + r"((?:::\w+)+)", no_use):
                paths.append(([child] + [s for s in m.group(1).split("::") if s], 0))
        for segs, d in paths:
            mod = resolve(segs, here, children, d)
            if mod is None:
                continue
            target = file_of(mod, files)
            if target != f:
                edges[f].add(target)
    return edges


def sccs(edges):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def rel(p):
    return str(p.relative_to(SRC))


def main():
    edges = graph()
    if "--edges" in sys.argv:
        for f in sorted(edges):
            for t in sorted(edges[f]):
                print(f"{rel(f)} -> {rel(t)}")
        return 0
    comps = sccs(edges)
    if "--layers" in sys.argv:
        for comp in comps:  # Tarjan emits components in reverse topological order
            print(", ".join(sorted(rel(c) for c in comp)))
        return 0
    bad = 0
    for comp in comps:
        if len(comp) > 1:
            bad += 1
            print(f"loop through {len(comp)} files: " + ", ".join(sorted(rel(c) for c in comp)))
    for f in sorted(edges):
        r = rel(f)
        names_scene = any(t.is_relative_to(SRC / "scene") for t in edges[f])
        if names_scene and any(r == p or r.startswith(p) for p in NO_SCENE):
            bad += 1
            print(f"{r} names the scene module")
    print(f"{len(edges)} files, {sum(len(e) for e in edges.values())} imports, "
          f"{sum(len(c) > 1 for c in comps)} loops")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
