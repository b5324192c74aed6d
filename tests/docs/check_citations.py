#!/usr/bin/env python3
"""tests/docs/check_citations.py SOURCE_DIR: the design notes the code cites are in the repository.

Every "docs/NAME.md section N" (or "NAME.md section N", "NAME.md N") in the sources must name a
file under docs/ that has a heading "## N." ; the sources must not point outside the repository
for their reference material (a DESIGN.md or facts file next to the checkout, ../shared): a
fresh clone has only what is in it. Exit 0 when every citation resolves, 1 naming each that does
not.
"""
import os
import re
import sys

SOURCE_EXT = (".hpp", ".cpp", ".h", ".py", ".sh", ".cmake", ".txt", ".md", ".toml")
CITE = re.compile(r"(?:docs/)?\b(DESIGN|epos4-facts)\.md(?:\s+section)?\s+(\d+)")
OUTSIDE = re.compile(r"\.\./shared\b|/work/shared|shared/facts|facts/epos4\.md|\bfacts file\b")


def sources(root):
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if not x.startswith(".") and not x.startswith("build") and x != "out")
        for f in sorted(files):
            if f.endswith(SOURCE_EXT) or f == "CMakeLists.txt":
                yield os.path.join(d, f)


def main():
    if len(sys.argv) != 2 or not os.path.isdir(sys.argv[1]):
        print("usage: check_citations.py SOURCE_DIR")
        return 2
    root = os.path.abspath(sys.argv[1])
    sections = {}
    for name in ("DESIGN", "epos4-facts"):
        path = os.path.join(root, "docs", name + ".md")
        if not os.path.exists(path):
            print("check_citations: FAIL: docs/%s.md is missing" % name)
            return 1
        sections[name] = set(re.findall(r"^## (\d+)\.", open(path).read(), re.M))
    problems, cited = [], 0
    for path in sources(root):
        rel = os.path.relpath(path, root)
        if rel == os.path.relpath(__file__, root):
            continue
        for n, line in enumerate(open(path, errors="replace"), 1):
            for m in CITE.finditer(line):
                cited += 1
                if m.group(2) not in sections[m.group(1)]:
                    problems.append("%s:%d cites %s.md section %s, which docs/%s.md does not have"
                                    % (rel, n, m.group(1), m.group(2), m.group(1)))
            if OUTSIDE.search(line):
                problems.append("%s:%d points outside the repository for its reference: %s"
                                % (rel, n, line.strip()))
    for p in problems:
        print("check_citations: FAIL: " + p)
    if problems:
        return 1
    print("check_citations: %d citations of docs/DESIGN.md and docs/epos4-facts.md, each to a section "
          "that exists; nothing cited from outside the repository" % cited)
    return 0


if __name__ == "__main__":
    sys.exit(main())
