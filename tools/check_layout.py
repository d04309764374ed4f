#!/usr/bin/env python3
"""check_layout.py [REPO]: the README's header -> source table against the tree.

Checks that every public header (include/turbojav/*.hpp) has a row, that every path the table
names exists, and that every source file under src/ (except src/tracker/, listed by the tracker
row by file name) is named in the table or in the Layout block. Prints each problem; exit 1 if any.
"""
import re
import sys
from pathlib import Path


def table_rows(readme):
    text = readme.read_text()
    start = text.index("| public header | implementation |")
    rows = []
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows.append((cells[0], cells[1]))
    layout = text[text.index("## Layout"):start]
    return rows, layout


def main(repo):
    repo = Path(repo)
    rows, layout = table_rows(repo / "README.md")
    problems = []
    named_headers = set()
    for hdr, _ in rows:
        for h in re.split(r",\s*", hdr):
            h = h.strip()
            named_headers.add(h if h.endswith(".hpp") else h + ".hpp")
    public = {p.name for p in (repo / "include" / "turbojav").glob("*.hpp")}
    for h in sorted(public - named_headers):
        problems.append(f"include/turbojav/{h}: no row in the README's header -> source table")
    for h in sorted(named_headers - public):
        problems.append(f"table row '{h}': no such public header")
    impl_text = " ".join(impl for _, impl in rows)
    paths = set(re.findall(r"\b((?:src|bindings|benchmarks)/[\w/]+\.(?:cpp|hpp))", impl_text))
    for p in sorted(paths):
        if not (repo / p).is_file():
            problems.append(f"table names {p}: no such file")
    # Tracker files are listed by bare name in its row (background.cpp, ...).
    bare = set(re.findall(r"\b([\w]+\.(?:cpp|hpp))\b", impl_text))
    for f in sorted((repo / "src").rglob("*")):
        if f.suffix not in (".cpp", ".hpp"):
            continue
        rel = f.relative_to(repo).as_posix()
        if rel in paths or rel in layout:
            continue
        if rel.startswith("src/tracker/") and f.name in bare:
            continue
        if rel.startswith("src/common/") and f.name in layout:
            continue
        problems.append(f"{rel}: not named in the README's table or Layout")
    for p in problems:
        print(p)
    print(f"{len(rows)} rows, {len(public)} public headers, {len(paths)} paths checked: "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1]))
