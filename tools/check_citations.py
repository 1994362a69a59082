#!/usr/bin/env python3
"""Every "ltd-model §N[.M]" citation in the tree names a section of docs/ltd-model.md.

The code, data files and docs cite the model description as "ltd-model §3",
"ltd-model §1, §6", "ltd-model.md §7" or "ltd-model §10.1". A section exists when
docs/ltd-model.md has a heading "## N. Title" or "### N.M Title". The check prints
`file:line: ...` for a citation of a missing section, or for a path to a model
description outside the repository, and fails.

Usage: tools/check_citations.py [--root DIR]
Exit 0: every citation resolves; 1: at least one does not. Standard library only.
"""
import argparse
import os
import re
import sys

from repo_files import tree_files

MODEL_DOC = "docs/ltd-model.md"
TEXT_EXTENSIONS = (".h", ".hpp", ".cpp", ".cc", ".md", ".json", ".txt", ".py", ".sh",
                   ".cmake", ".sql", ".js", ".html", ".css")
HEADING_RE = re.compile(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s")
SECTION = r"§\s*(\d+(?:\.\d+)*)"
# "ltd-model §3", "ltd-model.md §7", then any ", §6" / " and §11" continuing the list.
CITATION_RE = re.compile(r"ltd-model(?:\.md)?\s*" + SECTION + r"((?:\s*(?:,|and|&)\s*§\s*\d+(?:\.\d+)*)*)")
FOLLOW_RE = re.compile(SECTION)
# The model description is docs/ltd-model.md; a path to another copy is a dangling citation.
OUTSIDE_RE = re.compile(r"(?:shared/design/|\.\./)ltd-model")


def sections(root):
    found = set()
    with open(os.path.join(root, MODEL_DOC), encoding="utf-8") as f:
        for line in f:
            m = HEADING_RE.match(line)
            if m:
                found.add(m.group(1))
    return found


def text_files(root):
    return tree_files(root, TEXT_EXTENSIONS)


def citations(line):
    """Section numbers cited on one line of text, in order."""
    out = []
    for m in CITATION_RE.finditer(line):
        out.append(m.group(1))
        out.extend(FOLLOW_RE.findall(m.group(2)))
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=os.path.dirname(here), help="repository root")
    root = os.path.abspath(ap.parse_args().root)
    if not os.path.isfile(os.path.join(root, MODEL_DOC)):
        print(f"check_citations: {MODEL_DOC} is missing")
        return 1
    known = sections(root)
    this_file = os.path.relpath(os.path.abspath(__file__), root).replace(os.sep, "/")
    cited = bad = 0
    for rel in text_files(root):
        if rel == this_file:
            continue
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            for lineno, line in enumerate(f, 1):
                if "ltd-model" not in line:
                    continue
                if OUTSIDE_RE.search(line):
                    print(f"{rel}:{lineno}: cites a model description outside the repository; "
                          f"cite {MODEL_DOC} (\"ltd-model §N\")")
                    bad += 1
                for number in citations(line):
                    cited += 1
                    if number not in known:
                        print(f"{rel}:{lineno}: \"ltd-model §{number}\" names no section heading "
                              f"of {MODEL_DOC} (it has §{', §'.join(sorted(known, key=_order))})")
                        bad += 1
    if bad:
        print(f"check_citations: {bad} dangling citation(s)")
        return 1
    print(f"check_citations: {cited} citations, all resolve into {MODEL_DOC}")
    return 0


def _order(number):
    return [int(p) for p in number.split(".")]


if __name__ == "__main__":
    sys.exit(main())
