#!/usr/bin/env python3
"""Check the architecture rules of the robosoc workspace (Python 3.11+, stdlib only).

Usage: python3 tools/arch/check.py [--root .] [--json]; exit 1 on any FAIL, else 0.

1. No import circle of 3+ files (Tarjan SCCs over crates/*/src/**/*.rs minus test
   modules; A -> B when A names an item of B through `use` or a crate::, super::,
   self::, child-module or workspace-crate path). A module root (lib.rs, main.rs,
   mod.rs, a.rs beside a/) and its own submodule naming each other is fine; a larger
   circle that only exists through such pairs, and any other 2-file circle, is a
   WARN. Crate dependency cycles are FAILs.
2. Layering (LAYERS): normal and build dependencies point to lower layers only;
   same-layer ones only in the stage layer and only as listed in SAME_LAYER_ALLOW.
3. The binary crate has no src/lib.rs and fewer than BINARY_MAX_LINES lines.
4. Library crates neither depend on clap nor use clap:: paths or clap derives.
5. Library `pub fn`s and `pub trait` methods never return Result<_, String> or
   Result<_, (u8, String)>, at any depth of the return type.
6. Lines of Rust per crate (information).
Heuristic, not a Rust parser: comments, literals and #[cfg(test)] items are blanked;
a path resolves to the deepest module file it names; `pub use` re-exports are
followed (a `pub use` of a name its file does not use makes no edge, and users of
the name get an edge to the file defining it).
"""
import argparse
import json
import re
import sys
from pathlib import Path

import tomllib  # Python 3.11+

# ---- editable tables ------------------------------------------------------
LAYERS = {
    0: ["geom"],
    1: ["types"],
    2: ["sim", "vision", "track", "motion", "play", "log", "analysis", "capture"],
    3: ["league", "radio", "web"],
    4: ["runtime"],
    5: ["lab", "gym"],
    6: ["robosoc", "python"],
}
# Layers whose crates may use each other as listed in SAME_LAYER_ALLOW.
ALLOW_LAYERS = {2, 3}
# Same-layer dependencies allowed (dependent, dependency), each with its reason:
# play decides with track's predictions and motion's intents; log records sim's
# referee events; analysis reads logs; radio's bridge sends with league's UDP
# sockets rather than a copy of them. (Before the restructuring, track->vision
# and motion->track existed only for the data types now in `types`.)
SAME_LAYER_ALLOW = {
    ("play", "track"),
    ("play", "motion"),
    ("log", "sim"),
    ("analysis", "log"),
    ("radio", "league"),
}
BINARY_CRATE = "robosoc"
BINARY_MAX_LINES = 5000
# Circles of 3+ files that only exist through module roots and their own submodules
# naming each other (a lib.rs that hosts a shared trait and also builds its
# implementors) are WARNs; set True to make them FAILs.
ROOT_CIRCLES_FAIL = False
CLAP_DERIVES = {"Parser", "Args", "Subcommand", "ValueEnum"}
LAYER_OF = {c: layer for layer, cs in LAYERS.items() for c in cs}
DEP_KINDS = ("dependencies", "build-dependencies")  # dev-dependencies do not count

# ---- Cargo.toml -------------------------------------------------------------
def parse_cargo(path):
    """Return (package name, {dependency table kind: {dependency package names}})."""
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        sys.exit(print(f"check.py: {path}: {e}", file=sys.stderr) or 2)
    tables = [data] + list(data.get("target", {}).values())  # [target.'cfg(..)'.dependencies] too
    deps = {kind: {v.get("package", n) if isinstance(v, dict) else n
                   for t in tables for n, v in t.get(kind, {}).items()}
            for kind in ("dependencies", "build-dependencies", "dev-dependencies")}
    return data.get("package", {}).get("name"), deps


# ---- source text ----------------------------------------------------------
LITERAL = re.compile(r"""//[^\n]*|/\*.*?\*/|(?<![\w])b?r(#*)".*?"\1|"(?:\\.|[^"\\])*"|'(?:\\.[^']*|[^'\\])'""", re.S)
CFG_TEST = re.compile(r"#\s*\[\s*cfg\s*\(\s*(?:all\s*\(\s*)?test\b[^\]]*\]")
MOD_DECL = re.compile(r"(?<![\w])mod\s+(\w+)\s*([{;])")
USE_STMT = re.compile(r"(?<![\w])use\s+([^;]*);")
PUB_BEFORE = re.compile(r"(?<![\w])pub(?:\s*\([^)]*\))?\s*$")
CODE_PATH = re.compile(r"(?<![\w:])([A-Za-z_]\w*)((?:::[A-Za-z_]\w*)+)")
DEFINES = re.compile(r"(?<![\w])(?:(?:struct|enum|fn|trait|type|const|static|union|mod)\s+|macro_rules!\s*)(\w+)")


def blank(s):
    return re.sub(r"[^\n]", " ", s)


def strip_source(src):
    """Blank comments and string/char literals, keeping line numbers (a nested
    /* /* */ */ comment is cut at its first */)."""
    return LITERAL.sub(lambda m: blank(m.group()), src)


def block_end(text, start):
    """Index just past the item starting at `start`: its first `;` or its `{...}`."""
    depth = 0
    for j in range(start, len(text)):
        if text[j] == ";" and depth == 0:
            return j + 1
        depth += (text[j] == "{") - (text[j] == "}")
        if text[j] == "}" and depth == 0:
            return j + 1
    return len(text)


def drop_cfg_test(text):
    """Blank #[cfg(test)] items; return (text, names of out-of-line test modules)."""
    test_mods = []
    while (m := CFG_TEST.search(text)) is not None:
        end = block_end(text, m.end())
        decl = MOD_DECL.search(text, m.end(), end)
        if decl and decl.group(2) == ";":
            test_mods.append(decl.group(1))
        text = text[:m.start()] + blank(text[m.start():end]) + text[end:]
    return text, test_mods


def line_of(text, pos):
    return text.count("\n", 0, pos) + 1


def expand_use(tree, prefix=()):
    """`a::{b, c::{d@e, *}}` -> [(a, b), (a, c, d@e), (a, c, *)] (`@` marks `as`)."""
    out, depth, part = [], 0, ""
    for c in tree + ",":
        if c == "," and depth == 0:
            if "{" in part:
                head, inner = part.split("{", 1)
                out += expand_use(inner[: inner.rfind("}")], prefix + tuple(s for s in head.split("::") if s))
            elif part:
                out.append(prefix + tuple(s for s in part.split("::") if s and s != "self"))
            part = ""
        else:
            depth += (c == "{") - (c == "}")
            part += c
    return out


# ---- workspace model ------------------------------------------------------
class Crate:
    def __init__(self, dirpath):
        self.dir, self.name, self.src = dirpath, dirpath.name, dirpath / "src"
        self.package, self.deps = parse_cargo(dirpath / "Cargo.toml")
        self.ident = (self.package or self.name).replace("-", "_")
        self.root = self.src / ("lib.rs" if (self.src / "lib.rs").exists() else "main.rs")
        self.files = sorted(self.src.rglob("*.rs")) if self.src.exists() else []
        self.lines = sum(len(f.read_text(errors="replace").splitlines()) for f in self.files)
        self.ws_deps = set()  # workspace crates (by directory) in DEP_KINDS

    def modpath(self, f):
        parts = list(f.relative_to(self.src).parts)
        if parts in (["lib.rs"], ["main.rs"]):
            return []
        return parts[:-1] if parts[-1] == "mod.rs" else parts[:-1] + [parts[-1][:-3]]

    def mod_file(self, modpath):
        if not modpath:
            return self.root
        base = self.src.joinpath(*modpath)
        return next((c for c in (base.with_name(base.name + ".rs"), base / "mod.rs") if c.exists()), None)

    def resolve(self, base, segs):
        """(deepest module file named by `segs` from module `base`, remaining segments)."""
        cur = list(base)
        while cur and self.mod_file(cur) is None:  # inside an inline module: its file
            cur.pop()
        target, cur, segs = self.mod_file(cur), list(base), list(segs)
        while segs and self.mod_file(cur + [segs[0]]) is not None:
            cur.append(segs.pop(0))
            target = self.mod_file(cur)
        return target, segs


def scan_file(crate, f, crates_by_ident):
    """Return (cleaned text, test module names, refs, re-exports) of one file.

    refs: (line, target file, item name or None); re-exports: (public name,
    target file, item name or None, is_glob)."""
    text, test_mods = drop_cfg_test(strip_source(f.read_text(errors="replace")))
    code = USE_STMT.sub(lambda m: blank(m.group()), text)
    base = crate.modpath(f)
    inline = [(m.group(1), m.end() - 1, block_end(text, m.end() - 1))
              for m in MOD_DECL.finditer(text) if m.group(2) == "{"]
    refs, reexports = [], []

    def resolve(pos, segs):
        mp = base + [name for name, s, e in inline if s < pos < e]
        first, segs = segs[0], list(segs[1:])
        if first == "crate":
            return crate.resolve([], segs)
        if first in ("super", "self"):
            while first == "super" and mp:
                mp, first = mp[:-1], segs.pop(0) if segs and segs[0] == "super" else "self"
            return crate.resolve(mp, segs)
        if first in crates_by_ident:
            return crates_by_ident[first].resolve([], segs)
        if crate.mod_file(mp + [first]) is not None:  # a child module, named relatively
            return crate.resolve(mp, [first] + segs)
        return None, []

    for m in USE_STMT.finditer(text):
        public = PUB_BEFORE.search(text, max(0, m.start() - 40), m.start())
        tree = re.sub(r"\s+", "", re.sub(r"\s+as\s+", "@", m.group(1)))
        for segs in expand_use(tree):
            last, _, alias = segs[-1].partition("@")
            target, rest = resolve(m.start(), segs[:-1] + (last,))
            if target is None:
                continue
            item = rest[0] if rest and rest[0] != "*" else None
            name = alias or last
            used = last != "*" and re.search(rf"(?<![\w]){re.escape(name)}(?![\w])", code)
            if public:
                # A re-export resolves users to the defining file, whether or not the
                # re-exporting file uses the name itself.
                reexports.append((name, target, item, last == "*"))
            if not public or used:
                refs.append((line_of(text, m.start()), target, item))
    for m in CODE_PATH.finditer(code):
        target, rest = resolve(m.start(), [m.group(1)] + m.group(2).split("::")[1:])
        if target is not None:
            refs.append((line_of(text, m.start()), target, rest[0] if rest else None))
    return text, test_mods, refs, reexports


def tarjan(graph):
    """Strongly connected components of {node: {successors}}."""
    index, low, stack, on, sccs = {}, {}, [], set(), []
    sys.setrecursionlimit(max(10000, 4 * len(graph)))

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while not scc or scc[-1] != v:
                scc.append(stack.pop())
                on.discard(scc[-1])
            sccs.append(sorted(scc))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sccs


# ---- rule 5 helpers -------------------------------------------------------
RESULT_ERR = {"String", "std::string::String", "alloc::string::String", "(u8,String)"}
PUB_FN = re.compile(r"(?<![\w)])pub\s+(?:(?:const|async|unsafe|extern\s*(?:\"[^\"]*\")?)\s+)*fn\s+(\w+)")
PUB_TRAIT = re.compile(r"(?<![\w)])pub\s+(?:unsafe\s+)?trait\s+\w+[^{;]*\{")
ANY_FN = re.compile(r"(?<![\w])fn\s+(\w+)")
DERIVE = re.compile(r"#\s*\[\s*derive\s*\(([^)]*)\)")


def string_result(ret):
    """True when a return type contains Result<_, String> (at any depth)."""
    for m in re.finditer(r"(?<![\w])Result\s*<", ret):
        depth, args, i = 1, [""], m.end()
        while i < len(ret) and depth:
            if ret.startswith("->", i):
                args[-1], i = args[-1] + "->", i + 2
                continue
            depth += (ret[i] in "<([") - (ret[i] in ">)]")
            if ret[i] == "," and depth == 1:
                args.append("")
            elif depth:
                args[-1] += ret[i]
            i += 1
        if len(args) >= 2 and re.sub(r"\s+", "", args[1]) in RESULT_ERR:
            return True
    return False


def signature_return(text, j):
    """Return type of the fn whose name ends at `j`: after the parameters' `->`, up
    to the `{` or `;` that ends the signature, without a `where` clause."""
    depth, start, params = 0, None, False
    while j < len(text) and not (text[j] in "{;" and depth == 0):
        if text.startswith("->", j):  # not a closing angle bracket
            start = j + 2 if params and depth == 0 and start is None else start
            j += 2
            continue
        depth += (text[j] in "<([") - (text[j] in ">)]")
        params = params or (text[j] == ")" and depth == 0)
        j += 1
    return "" if start is None else re.split(r"(?<![\w])where(?![\w])", text[start:j])[0]


# ---- the checks -------------------------------------------------------------
def check(root):
    # The Python extension (python/, a workspace member outside crates/) is checked like a crate.
    dirs = sorted((root / "crates").iterdir()) + [root / "python"]
    crates = {d.name: Crate(d) for d in dirs if (d / "Cargo.toml").exists()}
    by_pkg = {c.package: c for c in crates.values()}
    by_ident = {c.ident: c for c in crates.values()}
    findings = []
    note = lambda level, rule, msg: findings.append({"level": level, "rule": rule, "message": msg})
    rel = lambda f: str(f.relative_to(root))

    # rule 1: the file graph, re-exports followed
    scans, defined, reexp, test_files = {}, {}, {}, set()
    for c in crates.values():
        for f in c.files:
            text, test_mods, refs, reexp[f] = scan_file(c, f, by_ident)
            scans[f], defined[f] = (c, text, refs), set(DEFINES.findall(text))
            test_files |= {c.mod_file(c.modpath(f) + [name]) for name in test_mods}
    test_files = {f for f in scans if f in test_files or f.name == "tests.rs"}

    def source_of(target, item):
        for _ in range(8):  # follow chains of re-exports
            if item is None or item in defined.get(target, ()):
                return target
            hit = next(((t, i) for n, t, i, glob in reexp.get(target, ()) if not glob and n == item), None)
            exports = lambda t: item in defined.get(t, ()) or any(x[0] == item for x in reexp.get(t, ()))
            hit = hit or next(((t, item) for n, t, i, glob in reexp.get(target, ()) if glob and exports(t)), None)
            if hit is None:
                return target
            target, item = hit
        return target

    graph, where = {}, {}
    for f, (c, text, refs) in scans.items():
        if f in test_files:
            continue
        graph[f] = set()
        for line, target, item in refs:
            t = source_of(target, item)
            if t != f and t in scans and t not in test_files:
                graph[f].add(t)
                where.setdefault((f, t), line)
    # A module root and its own submodule naming each other is fine; circles that
    # need such a root -> submodule edge are WARNs (FAILs with ROOT_CIRCLES_FAIL).
    owns = lambda p, q: (p.parent if p.name in ("lib.rs", "main.rs", "mod.rs") else p.with_suffix("")) in q.parents
    mutual = lambda f, t: owns(f, t) and f in graph[t]
    hard = [s for s in tarjan({f: {t for t in ts if not mutual(f, t)} for f, ts in graph.items()}) if len(s) > 1]
    full = [s for s in tarjan(graph) if len(s) > 1 and not any(set(h) <= set(s) for h in hard)]
    cycles = []
    for scc in hard + full:
        names = ", ".join(rel(f) for f in scc)
        if scc in full and len(scc) == 2 and (owns(*scc) or owns(*scc[::-1])):
            continue  # a module root and one of its own submodules: fine
        if scc in full:
            note("FAIL" if ROOT_CIRCLES_FAIL else "WARN", 1,
                 f"{len(scc)}-file circle only through module roots and own submodules naming each other: {names}")
        else:
            note("FAIL" if len(scc) > 2 else "WARN", 1, f"{len(scc)}-file import circle: {names}")
        cycles.append({"files": [rel(f) for f in scc], "level": findings[-1]["level"],
                       "edges": [f"{rel(a)}:{where[(a, b)]} -> {rel(b)}"
                                 for a in scc for b in sorted(graph[a]) if b in scc]})
    for c in crates.values():
        c.ws_deps = {by_pkg[p].name for k in DEP_KINDS for p in c.deps.get(k, ()) if p in by_pkg}
    for scc in tarjan({c.name: c.ws_deps for c in crates.values()}):
        if len(scc) > 1:
            note("FAIL", 1, "crate dependency cycle among: " + ", ".join(scc))

    # rule 2: layering
    used_allow = set()
    for c in crates.values():
        if c.name not in LAYER_OF:
            note("WARN", 2, f"crate {c.name} is not in the layer table")
            continue
        for d in sorted(c.ws_deps):
            lc, ld = LAYER_OF[c.name], LAYER_OF.get(d)
            if ld is None:
                note("WARN", 2, f"{c.name} depends on {d}, which is not in the layer table")
            elif ld > lc:
                note("FAIL", 2, f"upward dependency: {c.name} (layer {lc}) -> {d} (layer {ld})")
            elif ld == lc and lc in ALLOW_LAYERS and (c.name, d) in SAME_LAYER_ALLOW:
                used_allow.add((c.name, d))
            elif ld == lc:
                note("FAIL", 2, f"same-layer dependency not allowed: {c.name} -> {d} (layer {ld})")

    # rule 3: the binary crate
    binary = crates.get(BINARY_CRATE)
    if binary is None:
        note("WARN", 3, f"no crates/{BINARY_CRATE}")
    else:
        if (binary.src / "lib.rs").exists():
            note("FAIL", 3, f"crates/{BINARY_CRATE}/src/lib.rs exists: the binary crate must not be a library")
        if binary.lines >= BINARY_MAX_LINES:
            note("FAIL", 3, f"crates/{BINARY_CRATE}/src has {binary.lines} lines (limit: under {BINARY_MAX_LINES})")

    # rules 4 and 5: library crates
    for c in crates.values():
        if c.name != BINARY_CRATE and any("clap" in c.deps.get(k, ()) for k in DEP_KINDS):
            note("FAIL", 4, f"crates/{c.name}/Cargo.toml depends on clap")
    for f, (c, text, _) in sorted(scans.items()):
        if c.name == BINARY_CRATE or f in test_files:
            continue
        derive_lines = set()
        for m in DERIVE.finditer(text):
            hit = {s.strip().split("::")[-1] for s in m.group(1).split(",")} & CLAP_DERIVES
            if hit:
                derive_lines.add(line := line_of(text, m.start()))
                note("FAIL", 4, f"{rel(f)}:{line}: derive({', '.join(sorted(hit))}) in a library crate")
        for line in sorted({line_of(text, m.start()) for m in re.finditer(r"(?<![\w])clap\s*::", text)} - derive_lines):
            note("FAIL", 4, f"{rel(f)}:{line}: clap path in a library crate")
        fns = list(PUB_FN.finditer(text))
        for t in PUB_TRAIT.finditer(text):
            fns += ANY_FN.finditer(text, t.end(), block_end(text, t.end() - 1))
        for m in sorted(fns, key=lambda m: m.start()):
            if string_result(signature_return(text, m.end())):
                note("FAIL", 5, f"{rel(f)}:{line_of(text, m.start(1))}: fn {m.group(1)} returns Result<_, String>")

    # rule 6: sizes
    total = sum(c.lines for c in crates.values()) or 1
    sizes = sorted(((c.name, c.lines, round(100.0 * c.lines / total, 1)) for c in crates.values()), key=lambda x: -x[1])
    fails = [x for x in findings if x["level"] == "FAIL"]
    return {
        "ok": not fails,
        "failures": fails,
        "warnings": [x for x in findings if x["level"] == "WARN"],
        "cycles": cycles,
        "file_graph": {"files": len(graph), "edges": sum(map(len, graph.values())),
                       "test_files_skipped": sorted(rel(f) for f in test_files)},
        "same_layer_allow": [{"from": a, "to": b, "in_use": (a, b) in used_allow} for a, b in sorted(SAME_LAYER_ALLOW)],
        "binary_lines": binary.lines if binary else None,
        "lines": [{"crate": n, "lines": l, "percent": p} for n, l, p in sizes],
        "total_lines": total,
    }


def print_text(r, root):
    g = r["file_graph"]
    print(f"robosoc architecture check: {root}")
    print(f"file graph: {g['files']} files, {g['edges']} edges;"
          f" test-module files skipped: {len(g['test_files_skipped'])}")
    for rule in range(1, 6):
        items = [x for x in r["failures"] + r["warnings"] if x["rule"] == rule]
        print(f"\nRule {rule}: " + (f"{len(items)} finding(s)" if items else "ok"))
        for x in items:
            print(f"  {x['level']}  {x['message']}")
        if rule == 1:
            for cyc in r["cycles"]:
                print(f"  edges inside the {len(cyc['files'])}-file circle ({cyc['level']}):")
                print("".join(f"    {e}\n" for e in cyc["edges"]), end="")
        if rule == 2:
            print("  same-layer allow-list (review it): " + ", ".join(
                f"{a['from']}->{a['to']}" + ("" if a["in_use"] else " (unused)") for a in r["same_layer_allow"]))
        if rule == 3 and r["binary_lines"] is not None:
            print(f"  crates/{BINARY_CRATE}/src: {r['binary_lines']} lines (limit: under {BINARY_MAX_LINES})")
    print("\nRule 6: lines of Rust in src")
    for x in r["lines"]:
        print(f"  {x['crate']:<12} {x['lines']:>7}  {x['percent']:5.1f}%")
    top = r["lines"][0] if r["lines"] else {"crate": "-", "percent": 0}
    print(f"  {'total':<12} {r['total_lines']:>7}   biggest crate: {top['crate']} ({top['percent']:.1f}%)")
    print(f"\n{'OK' if r['ok'] else 'FAIL'}: {len(r['failures'])} failure(s), {len(r['warnings'])} warning(s)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=".", help="workspace root (default: .)")
    ap.add_argument("--json", action="store_true", help="print the findings as one JSON object")
    args = ap.parse_args()
    root = Path(args.root).resolve()
    if not (root / "crates").is_dir():
        print(f"check.py: no crates/ directory under {root}", file=sys.stderr)
        return 2
    report = check(root)
    print(json.dumps(report, indent=2)) if args.json else print_text(report, root)
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
