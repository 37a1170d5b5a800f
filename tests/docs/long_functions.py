#!/usr/bin/env python3
"""Lists the function bodies in C++ files longer than LIMIT lines, longest first.

usage: long_functions.py [--check] LIMIT DIR...   (e.g. 80 core oracles reports)

With --check (the ctest cl_long_functions) it exits 1 when a body over LIMIT lines gives no
reason, so a new long function fails CI instead of waiting for the next clean-up.

A brace scan, not a parser: comments, strings and raw strings are blanked first, then every
top-level body whose header has a ')' (and is not a namespace, class, enum or initialiser) is
a function. A function preceded by a "// Long on purpose:" comment is marked "(reason given)":
CONTRIBUTING.md asks that a body longer than a screenful or two says why above it.
"""
import re, sys, pathlib

def strip(text):
    # blank out comments, strings and chars, keep newlines
    out = []; i = 0; n = len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i); j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2); j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = ')' + m.group(1) + '"'
            j = text.find(end, i); j = n if j < 0 else j + len(end)
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c in '"\'':
            if c == "'" and i > 0 and (text[i-1].isalnum()):  # digit separator
                out.append(' '); i += 1; continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == '\\' else 1
            out.append(c + ' ' * (j - i - 1) + c); i = j + 1
        else:
            out.append(c); i += 1
    return ''.join(out)

CONTROL = re.compile(r'\b(if|for|while|switch|catch)\s*$')

def reason(raw, line):
    """' (reason given)' when 'Long on purpose' stands in the header or comments above the body."""
    for text in reversed(raw.split('\n')[:line]):
        if 'Long on purpose' in text:
            return ' (reason given)'
        if text.rstrip().endswith((';', '}')):  # the entity before this one
            break
    return ''


def scan(path, limit):
    raw = path.read_text(errors='replace')
    text = strip(raw)
    stack = []  # entries: 'scope' or ('func', start_line, name)
    line = 1; res = []
    for i, c in enumerate(text):
        if c == '\n': line += 1
        elif c == '{':
            in_func = any(isinstance(s, tuple) for s in stack)
            kind = 'scope'
            if not in_func:
                head = text[max(0, i - 600):i]
                # header since the last ; { or }
                k = max(head.rfind(';'), head.rfind('{'), head.rfind('}'))
                head = head[k + 1:]
                flat = ' '.join(head.split())
                if ')' in flat and not re.match(r'^(namespace|struct|class|enum|union|extern)\b', flat):
                    m = re.search(r'([~\w:<>]+(?:operator\S*)?)\s*\(', flat)
                    name = m.group(1) if m else flat[:40]
                    if not re.search(r'=\s*$', flat) and not re.match(r'^\w+\s*=', flat):
                        kind = ('func', line, name)
            stack.append(kind)
        elif c == '}':
            if stack:
                top = stack.pop()
                if isinstance(top, tuple):
                    length = line - top[1] + 1
                    if length > limit:
                        res.append((length, f'{path}:{top[1]}-{line}', top[2] + reason(raw, top[1])))
    return res

def main():
    args = sys.argv[1:]
    check = args[:1] == ['--check']
    if check: args = args[1:]
    limit = int(args[0]); rows = []
    for root in args[1:]:
        for p in sorted(pathlib.Path(root).rglob('*')):
            if p.suffix in ('.cpp', '.h', '.hpp', '.cc') and p.is_file():
                rows += scan(p, limit)
    for length, where, name in sorted(rows, reverse=True):
        print(f'{length:5d}  {where}  {name}')
    if not check: return 0
    unexplained = [r for r in rows if not r[2].endswith('(reason given)')]
    for length, where, name in sorted(unexplained, reverse=True):
        print(f'{where}: {name} is {length} lines (over {limit}) without a "// Long on purpose:" '
              'reason above it: split it into its stages, or say why it stays long',
              file=sys.stderr)
    return 1 if unexplained else 0

if __name__ == "__main__":
    sys.exit(main())
