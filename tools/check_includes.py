#!/usr/bin/env python3
"""Checks that every #include "interplay/..." runs the way the modules depend on each other.

Run by ctest (tests/CMakeLists.txt passes the modules and test suites as the build defines them):

  check_includes.py ROOT --module NAME=FOLDER:USED,... ... --suite FOLDER=USED,... ...

A module's headers are FOLDER/include/interplay/...; a file inside a module's FOLDER may include
headers of that module and of the modules it uses, directly or through others; a file inside a
test suite's FOLDER those of the modules the suite uses. Every other file under engine/,
kernels/, tools/, bench/, tests/ and python/ (the programs, benchmarks, test helpers, the Python
module) may include any module. An include of a header that no module has, or a relative include
that leaves its folder, fails too. Prints one line per problem naming file, line and modules, and
exits 1 when there is any.
"""

import argparse
import os
import re
import sys

SCANNED = ("engine", "kernels", "tools", "bench", "tests", "python")
SOURCE_ENDINGS = (".c", ".cc", ".cpp", ".h", ".hpp")
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]((interplay/[^">]+)|([^">]*\.\./[^">]*))[">]')


def parse_uses(text):
    return [m for m in text.split(",") if m]


def closure(module, uses):
    seen, todo = set(), [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(uses.get(m, []))
    return seen


def owner_of(path, folders):
    """The module or suite whose folder holds path (the longest match), or None."""
    best = None
    for folder, owner in folders.items():
        if path.startswith(folder + "/") and (best is None or len(folder) > len(best[0])):
            best = (folder, owner)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root")
    ap.add_argument("--module", action="append", default=[], metavar="NAME=FOLDER:USED,...")
    ap.add_argument("--suite", action="append", default=[], metavar="FOLDER=USED,...")
    args = ap.parse_args()

    uses, folders, headers = {}, {}, {}
    for spec in args.module:
        name, rest = spec.split("=", 1)
        folder, used = rest.split(":", 1)
        uses[name] = parse_uses(used)
        folders[folder] = ("module", name)
        include_dir = os.path.join(args.root, folder, "include")
        for dirpath, _, files in os.walk(include_dir):
            for f in files:
                rel = os.path.relpath(os.path.join(dirpath, f), include_dir).replace(os.sep, "/")
                headers[rel] = name
    for spec in args.suite:
        folder, used = spec.split("=", 1)
        folders[folder] = ("suite", parse_uses(used))

    problems, checked, files_read = [], 0, 0
    for top in SCANNED:
        for dirpath, dirnames, files in os.walk(os.path.join(args.root, top)):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
            for f in sorted(files):
                if not f.endswith(SOURCE_ENDINGS):
                    continue
                path = os.path.relpath(os.path.join(dirpath, f), args.root).replace(os.sep, "/")
                found = owner_of(path, folders)
                own, who, allowed = None, None, None
                if found is not None and found[1][0] == "module":
                    own = found[1][1]
                    who, allowed = f"module {own}", closure(own, uses)
                elif found is not None:
                    who = f"test suite {found[0]}"
                    allowed = set().union(*(closure(m, uses) for m in found[1][1]))
                files_read += 1
                with open(os.path.join(args.root, path), encoding="utf-8", errors="replace") as src:
                    for line_no, line in enumerate(src, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        checked += 1
                        where = f"{path}:{line_no}"
                        if m.group(3) is not None:
                            problems.append(f'{where}: includes "{m.group(3)}" by a relative path out of its folder; '
                                            f'include the module header "interplay/<module>/..." instead')
                            continue
                        header = m.group(2)
                        module = headers.get(header)
                        if module is None:
                            problems.append(f'{where}: includes "{header}", which no module has '
                                            f'(a module header is interplay/<module>/NAME, or one of the installed '
                                            f'interplay/types.hpp, error.hpp, engine.hpp, interplay_c.h)')
                            continue
                        if allowed is None or module in allowed:
                            continue
                        if own is not None and own in closure(module, uses):
                            how = f"the include runs the wrong way: {module} is above {own} ({module} uses {own})"
                        else:
                            how = f"{module} is not among the modules it uses"
                        problems.append(f'{where}: {who} includes "{header}" of module {module}; {how}. '
                                        f'It may include: {", ".join(sorted(allowed))}')
    for p in problems:
        print(p)
    print(f"include direction: {checked} includes in {files_read} files checked, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
