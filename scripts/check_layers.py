#!/usr/bin/env python3
"""Checks the folder layering: a folder includes only itself and the folders below it.

    scripts/check_layers.py [ROOT]
    scripts/check_layers.py --self-test   (proves the check fails on planted breaks)

Lowest first: core <- render, nn (peers: neither includes the other) <- dataset <- train <- eval;
runtime on core, render and nn only; cli and bench on top. tests/<folder>/ may include what
<folder> may, and the tests of those folders. Every project include ("folder/...") of every
.h/.cc file is checked; exits 1 naming each file, line and include that breaks the rule.
"""
import pathlib
import re
import sys

# What each folder may include (itself included).
ALLOWED = {
    "core": {"core"},
    "render": {"core", "render"},
    "nn": {"core", "nn"},
    "dataset": {"core", "render", "dataset"},
    "train": {"core", "render", "nn", "dataset", "train"},
    "eval": {"core", "render", "nn", "dataset", "train", "eval"},
    "runtime": {"core", "render", "nn", "runtime"},
}
ALLOWED["cli"] = set().union(*ALLOWED.values()) | {"cli"}
ALLOWED["bench"] = ALLOWED["cli"] | {"bench"}
FOLDERS = set(ALLOWED)
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def allowed_for(rel):
    parts = rel.parts
    if parts[0] == "tests" and len(parts) > 2 and parts[1] in FOLDERS:
        own = ALLOWED[parts[1]]
        return own | {"tests/" + f for f in own}, "tests/" + parts[1]
    if parts[0] in FOLDERS:
        return ALLOWED[parts[0]], parts[0]
    return None, None


def check(root):
    bad = []
    checked = 0
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".h", ".cc") or not path.is_file():
            continue
        rel = path.relative_to(root)
        if rel.parts[0].startswith("build") or rel.parts[0].startswith("."):
            continue
        allowed, owner = allowed_for(rel)
        if allowed is None:
            continue
        checked += 1
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            inc = m.group(1)
            top = inc.split("/")[0]
            key = "/".join(inc.split("/")[:2]) if top == "tests" else top
            if top not in FOLDERS and top != "tests":
                continue  # a generated or third-party header
            if key not in allowed:
                bad.append(f"{rel}:{n}: {owner}/ includes \"{inc}\" ({key}/ is not below {owner}/; "
                           f"{owner}/ may include {', '.join(sorted(allowed))})")
    return checked, bad


def self_test():
    """A tree with one allowed include and three planted breaks: each break must be reported."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        files = {
            "nn/a.h": '#include "core/error.h"\n',            # allowed
            "nn/b.h": '#include "train/x.h"\n',               # above
            "render/c.cc": '#include "nn/tensor.h"\n',        # sideways peer
            "tests/nn/d_test.cc": '#include "tests/dataset/p.h"\n',  # a test above
        }
        for name, text in files.items():
            (root / name).parent.mkdir(parents=True, exist_ok=True)
            (root / name).write_text(text)
        checked, bad = check(root)
        flagged = sorted(b.split(":")[0] for b in bad)
        want = ["nn/b.h", "render/c.cc", "tests/nn/d_test.cc"]
        if checked != 4 or flagged != want:
            print(f"check_layers self-test FAILED: checked {checked}, flagged {flagged}, expected {want}")
            return 1
    print("check_layers self-test: the three planted breaks were reported, the allowed include was not")
    return 0


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--self-test":
        return self_test()
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent.parent)
    checked, bad = check(root)
    for b in bad:
        print(b)
    if checked == 0:
        print(f"check_layers: no .h/.cc files found under {root}")
        return 1
    print(f"check_layers: {checked} files checked, {len(bad)} includes break the layering")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
