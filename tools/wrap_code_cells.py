"""Wrap code lines over 88 characters in notebook code cells, line by line.

Usage: ``python tools/wrap_code_cells.py notebooks/NAME.ipynb ...``.  For each line over the
limit, in this order: a long comment is split at a word; a line is broken after a comma inside
brackets (the rest aligned under the bracket, when that is not far right); a string literal
inside brackets is split into two adjacent literals (f-strings only between replacement
fields); a boolean or arithmetic expression is broken before an operator (parenthesised on
an ``assert`` or assignment line); and only if none of these applies, the top-level statement
holding the line is reformatted by ``ruff format`` (quotes kept).  Other lines are left alone,
so the change stays line-local and merges with edits of other cells.  A cell whose result
does not compile is left unchanged and reported.  What is left over 88 characters (for
example a single long f-string expression) is listed, to be wrapped by hand;
``tests/test_notebook_code_cells.py`` enforces the limits.
"""
import ast
import io
import json
import re
import subprocess
import sys
import tokenize
from pathlib import Path

LIMIT = 88
RUFF = str(Path(sys.executable).with_name("ruff"))


def split_point(body, maxlen, is_f):
    """index in body (after which to split) of a space, not inside {} for f-strings."""
    depth = 0; best = None
    for i, ch in enumerate(body):
        if is_f:
            if ch == "{": depth += 1
            elif ch == "}": depth -= 1
        if i >= maxlen: break
        if ch == " " and depth == 0 and i > 10:
            best = i
    return best

def fix_line_string(lines, li):
    src = "\n".join(lines) + "\n"
    try:
        toks = list(tokenize.generate_tokens(io.StringIO(src).readline))
    except (tokenize.TokenError, SyntaxError):
        return False
    depth = 0
    for t in toks:
        if t.type == tokenize.OP and t.string in "([{": depth += 1
        elif t.type == tokenize.OP and t.string in ")]}": depth -= 1
        if t.type == tokenize.STRING and t.start[0] - 1 == li and t.start[0] == t.end[0] and t.end[1] > LIMIT and depth > 0:
            s = t.string
            m = re.match(r"([rRbBfFuU]*)('|\")", s)
            if not m or s.startswith(m.group(1) + m.group(2) * 3):
                continue
            prefix, q = m.group(1), m.group(2)
            body = s[len(prefix) + 1:-1]
            col = t.start[1]
            maxlen = LIMIT - col - len(prefix) - 3
            k = split_point(body, maxlen, "f" in prefix.lower())
            if k is None:
                continue
            p1, p2 = body[:k + 1], body[k + 1:]
            if "f" in prefix.lower():
                pre1 = prefix if "{" in p1 else prefix.replace("f", "").replace("F", "")
                pre2 = prefix if "{" in p2 else prefix.replace("f", "").replace("F", "")
            else:
                pre1 = pre2 = prefix
            line = lines[li]
            first = line[:col] + pre1 + q + p1 + q
            second = " " * col + pre2 + q + p2 + q + line[t.end[1]:]
            lines[li:li + 1] = [first, second]
            return True
    return False

def fix_comment(lines, li):
    line = lines[li]
    m = re.match(r"^(\s*)# (.*)$", line)
    if not m:
        return False
    ind, text = m.groups()
    maxlen = LIMIT - len(ind) - 2
    k = text.rfind(" ", 0, maxlen)
    if k <= 0:
        return False
    lines[li:li + 1] = [f"{ind}# {text[:k]}", f"{ind}# {text[k + 1:]}"]
    return True

OPS = (" and ", " or ", " if ", " else ", " + ", " == ", " <= ", " < ", " for ")

def toks_of(lines):
    src = "\n".join(lines) + "\n"
    return list(tokenize.generate_tokens(io.StringIO(src).readline))

def fix_comma(lines, li):
    try:
        toks = toks_of(lines)
    except (tokenize.TokenError, SyntaxError):
        return False
    stack, best = [], None
    opens = {}
    # matching brackets
    st2 = []
    for i, t in enumerate(toks):
        if t.type == tokenize.OP and t.string in "([{": st2.append(i)
        elif t.type == tokenize.OP and t.string in ")]}": opens[st2.pop()] = i
    for i, t in enumerate(toks):
        if t.type == tokenize.OP and t.string in "([{":
            stack.append(i)
        elif t.type == tokenize.OP and t.string in ")]}":
            stack.pop()
        elif t.type == tokenize.OP and t.string == "," and stack and t.start[0] - 1 == li:
            o = toks[stack[-1]]
            close = toks[opens[stack[-1]]]
            far = close.start[0] - 1 > li or close.start[1] - t.end[1] >= 14
            if t.end[1] <= LIMIT - 1 and t.end[1] > 30 and far:
                col = o.start[1] + 1 if o.start[0] - 1 == li else len(lines[li]) - len(lines[li].lstrip())
                if col <= 44 and len(lines[li]) - t.end[1] + col <= LIMIT + 40:
                    best = (t.end[1], col)
    if best is None:
        return False
    k, col = best
    line = lines[li]
    rest = line[k:].lstrip()
    if not rest or rest.startswith("#"):
        return False
    lines[li:li + 1] = [line[:k], " " * col + rest]
    return True

def fix_op(lines, li):
    """Break before a boolean/arithmetic operator: inside brackets aligned under the bracket;
    at depth 0 on an `assert`/assignment line, by parenthesising the expression."""
    try:
        toks = toks_of(lines)
    except (tokenize.TokenError, SyntaxError):
        return False
    line = lines[li]
    # depth at each column of this line, and the innermost bracket col
    stack = []
    depth_at = {}
    for t in toks:
        if t.start[0] - 1 == li:
            depth_at[t.start[1]] = (len(stack), stack[-1] if stack else None)
        if t.type == tokenize.OP and t.string in "([{":
            stack.append((t.start[0] - 1, t.start[1]))
        elif t.type == tokenize.OP and t.string in ")]}":
            stack.pop()
    cands = []
    for t in toks:
        if t.start[0] - 1 != li or t.type not in (tokenize.NAME, tokenize.OP):
            continue
        if " " + t.string + " " not in OPS:
            continue
        c = t.start[1]
        if not (30 < c <= LIMIT - 1):
            continue
        d, opener = depth_at.get(c, (0, None))
        cands.append((c, d, opener, t.string))
    if not cands:
        return False
    # prefer the lowest depth, then the rightmost
    mind = min(d for _, d, _, _ in cands)
    for op_pref in ("and", "or", "else", "if", "for", "+", "==", "<=", "<"):
        sel = [x for x in cands if x[1] == mind and x[3] == op_pref]
        if sel:
            c, d, opener, _ = max(sel)
            break
    ind = len(line) - len(line.lstrip())
    if d == 0:  # a trailing comment would end up inside the parentheses: skip those
        m = re.match(r"^(\s*)(assert |[A-Za-z_][\w\[\]\"', ]*\s=\s)", line)
        if not m or "#" in line:
            return False
        start = m.end()
        lines[li:li + 1] = [line[:start] + "(" + line[start:c].rstrip(),
                            " " * (start + 1) + line[c:].lstrip() + ")"]
        return True
    ol, oc = opener
    col = oc + 1 if ol == li else ind + 4
    if col > 44:
        return False
    lines[li:li + 1] = [line[:c].rstrip(), " " * col + line[c:].lstrip()]
    return True

def fmt(src):
    r = subprocess.run([RUFF, "format", "--line-length", str(LIMIT),
                        "--config", "format.quote-style='preserve'", "-"],
                       input=src, capture_output=True, text=True)
    return r.stdout if r.returncode == 0 else None

def fix_ruff(lines, li):
    try:
        tree = ast.parse("\n".join(lines).replace("%matplotlib", "#"))
    except SyntaxError:
        return False
    for node in tree.body:
        if node.lineno - 1 <= li < node.end_lineno:
            a, b = node.lineno - 1, node.end_lineno
            if getattr(node, "decorator_list", None):
                a = min(d.lineno for d in node.decorator_list) - 1
            new = fmt("\n".join(lines[a:b]) + "\n")
            if new is None:
                return False
            new = new.rstrip("\n").split("\n")
            if new == lines[a:b]:
                return False
            lines[a:b] = new
            return True
    return False

def fix_src(src):
    lines = src.split("\n")
    for _ in range(80):
        bad = [i for i, l in enumerate(lines) if len(l) > LIMIT]
        done = False
        for i in bad:
            for f in (fix_comment, fix_comma, fix_line_string, fix_op, fix_ruff):
                if f(lines, i):
                    done = True
                    break
            if done:
                break
        if not done:
            break
    return "\n".join(lines)

if __name__ == "__main__":
    for p in sys.argv[1:]:
        nb = json.load(open(p)); n = 0
        for c in nb["cells"]:
            if c["cell_type"] != "code": continue
            src = "".join(c["source"]); new = fix_src(src)
            if new != src:
                try:
                    compile(new.replace("%matplotlib", "#"), p, "exec")
                except SyntaxError as e:
                    print("SKIP (syntax)", p, e); continue
                parts = new.split("\n")
                c["source"] = [l + "\n" for l in parts[:-1]] + ([parts[-1]] if parts[-1] else [])
                n += 1
        if n:
            open(p, "w").write(json.dumps(nb, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
        left = [(i, len(line)) for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code"
                for line in "".join(c["source"]).split("\n") if len(line) > LIMIT]
        print(f"{p}: {n} cells wrapped; still over {LIMIT}: {left}")
