#!/usr/bin/env python3
"""The module import graph of the core (crates/radiosity/src) has no loops.

Every module (a file: `scene/load/camera.rs` is `scene::load::camera`) is a node; an edge A → B
is a path in A's code that names B or an item of B: `use` trees (`crate::`, `super::`, `self::`
and child modules, groups expanded) and paths in the code, through the names those `use`s bring
in (`use crate::mesh;` then `mesh::adaptive::mark`). Comments, doc comments and `#[cfg(test)]`
items are left out: tests may reach downstream (a scene test may solve), the library may not.
A folder's files and its mod.rs may use each other (mod.rs re-exports, its files share its
items); a loop is one that runs through two top-level modules (`scene` and `solve`, say). Prints
the loops (strongly connected components) with the lines that make them, and exits 1 if any.

    python3 scripts/check_imports.py            # crates/radiosity/src
    python3 scripts/check_imports.py --graph    # also print every edge
"""

import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "radiosity", "src")



def module_path(rel):
    """`scene/load/mod.rs` → ['scene', 'load']; `pipeline.rs` → ['pipeline']."""
    parts = rel[:-3].split(os.sep)
    if parts[-1] == "mod":
        parts = parts[:-1]
    return parts


def code_lines(text):
    """The lines of `text` outside comments and `#[cfg(test)]` items, numbered from 1."""
    out = []
    skip_depth = None  # brace depth at which a cfg(test) item ends
    depth = 0
    pending_test = False
    in_block = False
    for n, line in enumerate(text.split("\n"), 1):
        s = line
        if in_block:
            if "*/" in s:
                s = s.split("*/", 1)[1]
                in_block = False
            else:
                continue
        if "/*" in s and '"' not in s.split("/*")[0]:
            before, after = s.split("/*", 1)
            if "*/" not in after:
                in_block = True
            s = before
        s = re.sub(r'"(\\.|[^"\\])*"', '""', s).split("//")[0]
        stripped = s.strip()
        if stripped.startswith("#[cfg(test)]"):
            pending_test = True
            continue
        opens, closes = s.count("{"), s.count("}")
        if skip_depth is None and pending_test and stripped:
            pending_test = False
            if opens > closes:
                skip_depth = depth
            elif stripped.endswith(";"):
                depth += opens - closes
                continue  # a one-line item (`mod tests;`, a `use`)
        if skip_depth is not None:
            depth += opens - closes
            if depth <= skip_depth:
                skip_depth = None
            continue
        depth += opens - closes
        out.append((n, s))
    return out


def modules():
    """Every module of the tree as a tuple path: ('scene',), ('scene', 'load'), …"""
    out = set()
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".rs") and f != "lib.rs":
                out.add(tuple(module_path(os.path.relpath(os.path.join(dirpath, f), ROOT))))
    return out


MODULES = modules()


def node(path):
    """The graph node of a module path: the top-level module, and for a folder its file or
    sub-folder (`scene::load`, `io::model`, `solve::hierarchical`); items of a folder's mod.rs
    belong to the folder's own node."""
    path = tuple(path)
    while path and path not in MODULES:
        path = path[:-1]
    return path


def targets(own, kind, rest):
    """The node that a `crate::…`/`super::…` path from module `own` names."""
    segs = [x for x in rest.split("::") if x]
    if kind == "crate":
        return [node(segs)] if segs else []
    # super::super::x from own = [a, b, c] climbs to [a] then names x
    path = list(own)
    while True:
        path = path[:-1]
        if segs and segs[0] == "super":
            segs = segs[1:]
            continue
        break
    return [node(path + segs)]


def split_top(text, sep=","):
    """`text` split at `sep` outside braces."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == sep and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [x.strip() for x in out if x.strip()]


def use_leaves(tree, prefix=()):
    """The paths of a use tree: `a::{b, c::{self, D}}` → (a, b), (a, c, self), (a, c, D)."""
    tree = tree.strip()
    if "{" in tree:
        head, rest = tree.split("{", 1)
        head = tuple(x for x in head.split("::") if x.strip())
        inner = rest[: rest.rindex("}")]
        for item in split_top(inner):
            yield from use_leaves(item, prefix + tuple(x.strip() for x in head))
    else:
        path = tree.split(" as ")[0]
        yield prefix + tuple(x.strip() for x in path.split("::") if x.strip())


def resolve(own, segs):
    """The absolute module path a path from module `own` starts with, or None (another crate)."""
    segs = list(segs)
    if not segs:
        return None
    if segs[0] == "crate":
        return segs[1:]
    if segs[0] in ("self", "super"):
        path = list(own)
        while segs and segs[0] in ("self", "super"):
            if segs.pop(0) == "super":
                path = path[:-1]
        return path + segs
    if tuple(own) + (segs[0],) in MODULES:
        return list(own) + segs  # a child module, named from its parent
    return None


USE = re.compile(r"\b(?:pub(?:\([^)]*\))?\s+)?use\s+([^;]*);", re.S)
INLINE = re.compile(r"\b([A-Za-z_][A-Za-z0-9_]*)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def edges():
    found = {}
    for dirpath, _, files in os.walk(ROOT):
        for f in sorted(files):
            if not f.endswith(".rs"):
                continue
            full = os.path.join(dirpath, f)
            rel = os.path.relpath(full, ROOT)
            if rel == "lib.rs" or f == "tests.rs" or os.sep + "tests" + os.sep in os.sep + rel:
                continue
            own = module_path(rel)
            here = node(own)
            lines = code_lines(open(full, encoding="utf-8").read())
            text = "\n".join(s for _, s in lines)
            line_of = lambda pos: lines[min(text[:pos].count("\n"), len(lines) - 1)][0]
            names = []
            aliases = {}
            for m in USE.finditer(text):
                for leaf in use_leaves(m.group(1)):
                    path = resolve(own, leaf)
                    if path is None:
                        continue
                    if path and path[-1] == "self":
                        path = path[:-1]
                    if path and path[-1] == "*":
                        path = path[:-1]
                    if tuple(path) in MODULES:
                        aliases[path[-1]] = path
                    names.append((node(path), line_of(m.start())))
            rest = USE.sub(lambda m: "\n" * m.group(0).count("\n"), text)
            for m in INLINE.finditer(rest):
                first, tail = m.group(1), [x for x in m.group(2).split("::") if x]
                if first in ("crate", "self", "super"):
                    path = resolve(own, [first] + tail)
                elif first in aliases:
                    path = aliases[first] + tail
                else:
                    path = resolve(own, [first] + tail)
                if path is not None:
                    names.append((node(path), line_of(m.start())))
            for t, n in names:
                where = found.setdefault((here, t), []) if t and t != here else None
                if where is not None and f"{rel}:{n}" not in where:
                    where.append(f"{rel}:{n}")
    return found


def loops(graph):
    """Strongly connected components with more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def name(n):
    return "::".join(n)


def main():
    found = edges()
    graph = {}
    for a, b in found:
        graph.setdefault(a, set()).add(b)
    if "--graph" in sys.argv:
        for a in sorted(graph):
            print(f"{name(a)} → {', '.join(name(b) for b in sorted(graph[a]))}")
    # a folder's files and its mod.rs may use each other (Rust's layout: mod.rs re-exports, its
    # files use its shared items); a loop is one that runs through two top-level modules
    bad = [c for c in loops(graph) if len({n[0] for n in c}) > 1]
    if not bad:
        print(f"check_imports: no loops among {len(graph)} modules of crates/radiosity/src")
        return 0
    for comp in bad:
        print("loop: " + " ↔ ".join(name(a) for a in comp))
        for a in comp:
            for b in comp:
                if (a, b) in found:
                    where = found[(a, b)]
                    more = f" (+{len(where) - 3} more)" if len(where) > 3 else ""
                    print(f"  {name(a)} → {name(b)}: {', '.join(where[:3])}{more}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
