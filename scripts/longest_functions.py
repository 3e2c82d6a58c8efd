#!/usr/bin/env python3
"""The N longest function bodies in hoikit's C++ sources, by lines (signature to closing brace).

Usage: python3 scripts/longest_functions.py [-n N] [--main] [DIR...]   (default: libs apps)
  --main  only the main() functions

A brace counter over the source with comments, string and character literals (raw strings
included) and preprocessor lines blanked out: a '{' at namespace, class or file scope whose
header (the text since the previous ';', '{' or '}' at that scope) has a parenthesis and is
not a class, struct, union, enum, namespace or an initialiser ('=' before the first '(') opens
a function; lambdas and local classes count towards the function that holds them. Test bodies
(TEST(...), TEST_F(...)) are functions too. Prints "lines  file:line  name", longest first.
"""
import argparse
import os
import re
import sys

EXTS = (".cc", ".cpp", ".h", ".hpp")


def blank(text):
    """Comments, literals and preprocessor lines replaced by spaces; newlines kept."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c == "#":
            # Preprocessor directive, with backslash continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" ")
                    out.append("\n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c in " \t":
            out.append(c)
            i += 1
            continue
        if c == "\n":
            out.append(c)
            i += 1
            line_start = True
            continue
        line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.extend(ch if ch == "\n" else " " for ch in text[i:j])
            i = j
            continue
        m = re.match(r'(?:u8|u|U|L)?R"([^(\s]*)\(', text[i:i + 40])
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = ")" + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.extend(ch if ch == "\n" else " " for ch in text[i:j])
            i = j
            continue
        if c == '"' or (c == "'" and not (i > 0 and text[i - 1].isalnum())):
            # A string or character literal (a ' after a digit or letter is a digit separator).
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.extend(ch if ch == "\n" else " " for ch in text[i:j])
            i = j
            continue
        out.append(c)
        i += 1
    return "".join(out)


SCOPE_WORDS = re.compile(r"\b(namespace|class|struct|union|enum)\b")


def functions(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        text = blank(f.read())
    # stack entries: "scope" (namespace/class/file-level braces we descend into), "func", "other"
    stack = []
    header_start = 0  # offset where the current scope-level header begins
    found = []
    func_start = None
    depth_in_func = 0
    i = 0
    for i, c in enumerate(text):
        if func_start is not None:
            if c == "{":
                depth_in_func += 1
            elif c == "}":
                depth_in_func -= 1
                if depth_in_func == 0:
                    start_off, name = func_start
                    first = text.count("\n", 0, start_off) + 1
                    last = text.count("\n", 0, i) + 1
                    found.append((last - first + 1, first, name))
                    func_start = None
                    header_start = i + 1
            continue
        if c == ";":
            header_start = i + 1
        elif c == "{":
            header = text[header_start:i]
            stripped = header.strip()
            paren = stripped.find("(")
            eq = stripped.find("=")
            is_scope = SCOPE_WORDS.search(stripped.split("(")[0]) is not None or stripped.startswith("extern")
            if paren >= 0 and not is_scope and (eq < 0 or eq > paren or "operator" in stripped[:paren]):
                name = " ".join(stripped[:paren].split()[-1:]) or "?"
                if name in ("TEST", "TEST_F", "TEST_P", "TYPED_TEST"):
                    close = stripped.find(")")
                    name = re.sub(r"\s+", " ", stripped[: close + 1])
                off = header_start + (len(header) - len(header.lstrip()))
                func_start = (off, name)
                depth_in_func = 1
            elif is_scope or not stripped:
                stack.append("scope")
                header_start = i + 1
            else:
                # An initialiser list or similar at scope level: skip to its matching brace.
                stack.append("other")
            header_start = i + 1 if stack and stack[-1] == "scope" else header_start
        elif c == "}":
            if stack:
                stack.pop()
            header_start = i + 1
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-n", type=int, default=10)
    ap.add_argument("--main", action="store_true", help="only main() functions")
    ap.add_argument("dirs", nargs="*", default=["libs", "apps"])
    args = ap.parse_args()
    rows = []
    for d in args.dirs:
        for root, _, files in os.walk(d):
            for fn in sorted(files):
                if fn.endswith(EXTS):
                    p = os.path.join(root, fn)
                    for lines, line, name in functions(p):
                        if args.main and name != "main":
                            continue
                        rows.append((lines, p, line, name))
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    for lines, p, line, name in rows[: args.n]:
        print(f"{lines:5d}  {p}:{line}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
