"""Every public declaration of lib/include/imuq/*.h carries a doxygen comment (its contract).

Checked per header: each function prototype, extern object, typedef, struct member, enumerator and #define IMUQ_*
macro (include guards excepted) must have a doxygen comment attached the way doxygen attaches it:
- before it: a `/** ... */` (or `/*! */`, `///`, `//!`) comment ending right before the declaration (only
  whitespace between; a `@file` block does not count), or
- after it: a `/**< ... */` (or `/*!<`, `///<`, `//!<`) comment starting on the line where the declaration ends
  (for a macro: anywhere on its logical line, continuation lines included; for an enumerator: after its comma).
As doxygen does, in a list `float a, b;` a comment before documents only `a` and a comment after only `b`.
Each header must also have a `@file` block (without one doxygen extracts none of the file's globals).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEADERS = sorted((ROOT / "lib" / "include" / "imuq").glob("*.h"))

IDENT = r"[A-Za-z_][A-Za-z0-9_]*"


@dataclass
class Comment:
    start: int
    end: int
    text: str

    @property
    def is_trailing_doc(self) -> bool:
        return self.text.startswith(("/**<", "/*!<", "///<", "//!<"))

    @property
    def is_leading_doc(self) -> bool:
        if self.is_trailing_doc or self.text.startswith("/**/"):
            return False
        if re.search(r"[@\\]file\b", self.text):
            return False
        return self.text.startswith(("/**", "/*!", "///", "//!"))


def split_comments(text: str) -> tuple[str, list[Comment]]:
    """The text with every comment and string literal blanked (newlines kept, offsets unchanged), and the comments."""
    code = list(text)
    comments: list[Comment] = []
    i, n = 0, len(text)
    while i < n:
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
        elif text[i] in "\"'":
            j = i + 1
            while j < n and text[j] != text[i]:
                j += 2 if text[j] == "\\" else 1
            j += 1
            for k in range(i + 1, j - 1):
                if code[k] != "\n":
                    code[k] = " "
            i = j
            continue
        else:
            i += 1
            continue
        comments.append(Comment(i, j, text[i:j]))
        for k in range(i, j):
            if code[k] != "\n":
                code[k] = " "
        i = j
    return "".join(code), comments


@dataclass
class Decl:
    kind: str
    name: str
    start: int  # where a leading doc must end right before (the declaration's first character)
    end: int  # where a trailing doc may start after (same line)
    leading: bool = True  # a leading doc comment counts for this declarator
    trailing: bool = True  # a trailing doc comment counts for this declarator


def line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def blank_preprocessor(code: str) -> tuple[str, list[tuple[int, int, str]]]:
    """Blanks every preprocessor logical line; returns (code, [(start, end, line text)])."""
    out = list(code)
    lines: list[tuple[int, int, str]] = []
    for m in re.finditer(r"^[ \t]*#(?:[^\n]*\\\n)*[^\n]*", code, re.M):
        lines.append((m.start(), m.end(), m.group(0)))
        for k in range(m.start(), m.end()):
            if out[k] != "\n":
                out[k] = " "
    return "".join(out), lines


def skip_ws(code: str, i: int) -> int:
    while i < len(code) and code[i].isspace():
        i += 1
    return i


def declarators(code: str, start: int, end: int, kind: str) -> list[Decl]:
    """The declarators of one member declaration code[start:end] (without the ';'), e.g. `float a, b[3]`."""
    body = code[start:end]
    # split at top-level commas (none inside brackets or parentheses)
    parts, depth, last = [], 0, 0
    for k, ch in enumerate(body):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append((last, k))
            last = k + 1
    parts.append((last, len(body)))
    decls = []
    for idx, (a, b) in enumerate(parts):
        piece = re.sub(r"\[[^\]]*\]", "", body[a:b])
        piece = re.sub(r":\s*\d+\s*$", "", piece)  # bit-field width
        names = re.findall(IDENT, piece)
        if not names:
            continue
        decls.append(Decl(kind, names[-1], start, end, leading=idx == 0, trailing=idx == len(parts) - 1))
    return decls


def parse_header(text: str) -> list[Decl]:
    code, comments = split_comments(text)
    code, pp_lines = blank_preprocessor(code)
    decls: list[Decl] = []

    # macros: #define IMUQ_*, except the include guard (#ifndef X / #define X)
    guards = set(re.findall(r"^[ \t]*#[ \t]*ifndef[ \t]+(" + IDENT + r")", text, re.M))
    for s, e, line in pp_lines:
        m = re.match(r"[ \t]*#[ \t]*define[ \t]+(IMUQ_" + r"[A-Za-z0-9_]*)", line)
        if m and m.group(1) not in guards:
            decls.append(Decl("macro", m.group(1), s + (len(line) - len(line.lstrip())), e))

    # top-level statements (extern "C" { ... } braces are transparent)
    i, n = 0, len(code)
    while i < n:
        i = skip_ws(code, i)
        if i >= n:
            break
        m = re.compile(r'extern\s+"C"\s*\{').match(text, i)
        if m:
            i = m.end()
            continue
        if code[i] == "}":  # the closing brace of extern "C"
            i += 1
            continue
        stmt_start = i
        depth, j, braces = 0, i, []
        while j < n:
            ch = code[j]
            if ch == "{":
                if depth == 0:
                    braces.append(j)
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0:
                    braces.append(j)
            elif ch == ";" and depth == 0:
                break
            j += 1
        stmt_end = j  # the ';'
        decls.extend(parse_statement(code, stmt_start, stmt_end, braces))
        i = j + 1
    return attach(text, code, comments, decls)


def parse_statement(code: str, start: int, end: int, braces: list[int]) -> list[Decl]:
    stmt = code[start:end]
    decls: list[Decl] = []
    head_end = braces[0] if braces else end
    head = code[start:head_end]
    if braces:
        body_start, body_end = braces[0] + 1, braces[1]
        is_enum = re.search(r"\benum\b", head) is not None
        if is_enum:
            for m in re.finditer(r"[^,]+", code[body_start:body_end]):
                piece = m.group(0)
                if not piece.strip():
                    continue
                name = re.match(r"\s*(" + IDENT + ")", piece)
                if name:
                    s = body_start + m.start() + name.start(1)
                    e = body_start + m.start() + len(piece.rstrip())  # a trailing doc may follow its comma
                    decls.append(Decl("enumerator", name.group(1), s, e))
        else:
            k = body_start
            while True:
                k = skip_ws(code, k)
                if k >= body_end:
                    break
                semi = code.find(";", k, body_end)
                if semi < 0:
                    break
                for d in declarators(code, k, semi, "member"):
                    d.start, d.end = k, semi + 1
                    decls.append(d)
                k = semi + 1
        tail = code[braces[1] + 1:end]
        names = re.findall(IDENT, tail)
        if re.match(r"\s*typedef\b", head) and names:
            decls.append(Decl("typedef", names[-1], start, end + 1))
        return decls
    if re.match(r"\s*typedef\b", stmt):
        names = re.findall(IDENT, re.sub(r"\([^()]*\)\s*$", "", stmt))
        decls.append(Decl("typedef", names[-1], start, end + 1))
    elif "(" in stmt:
        m = re.search(r"(" + IDENT + r")\s*\(", stmt)
        if m:
            decls.append(Decl("function", m.group(1), start, end + 1))
    else:
        names = re.findall(IDENT, re.sub(r"\[[^\]]*\]", "", stmt))
        if names:
            decls.append(Decl("variable", names[-1], start, end + 1))
    return decls


def attach(text: str, code: str, comments: list[Comment], decls: list[Decl]) -> list[Decl]:
    """The declarations without an attached doxygen comment."""
    ends = {c.end: c for c in comments}
    missing = []
    for d in decls:
        ok = False
        if d.leading:
            # walk back over whitespace from the declaration's start: a leading doc must end there
            k = d.start
            while k > 0 and text[k - 1] in " \t\r\n":
                k -= 1
            c = ends.get(k)  # a `///` comment ends at its newline, which the walk passes too
            ok = c is not None and c.is_leading_doc
        if not ok and d.trailing:
            # a trailing doc starting after the declaration's end, on the line where it ends (for a macro:
            # within its logical line)
            line_end = text.find("\n", d.end) if d.kind != "macro" else d.end
            line_end = len(text) if line_end < 0 else line_end
            for c in comments:
                if c.start >= (d.start if d.kind == "macro" else d.end) and c.start <= line_end:
                    if d.kind == "macro" or code[d.end:c.start].strip() in ("", ","):
                        if c.is_trailing_doc:
                            ok = True
                            break
        if not ok:
            missing.append(d)
    return missing


def undocumented(path: Path) -> list[str]:
    text = path.read_text()
    out = []
    for d in parse_header(text):
        out.append(f"{path.relative_to(ROOT)}:{line_of(text, d.start)}: {d.kind} {d.name}")
    if not re.search(r"/\*[*!][^*]*?[@\\]file\b", text):
        out.append(f"{path.relative_to(ROOT)}:1: no @file doxygen block")
    return out


def test_headers_found() -> None:
    assert len(HEADERS) >= 10


@pytest.mark.parametrize("path", HEADERS, ids=lambda p: p.name)
def test_public_declarations_are_documented(path: Path) -> None:
    missing = undocumented(path)
    assert not missing, "undocumented public declarations (add a /** */ or /**< */ comment):\n" + "\n".join(missing)


# ---- the checker itself must be able to fail ------------------------------------------------------------------

SAMPLE = '''/** @file sample.h */
#ifndef IMUQ_SAMPLE_H
#define IMUQ_SAMPLE_H
#define IMUQ_A 1 /**< documented */
#define IMUQ_B 2 /* plain comment: not documentation */
/** documented */
#define IMUQ_C(x) \\
    ((x) + 1)
#define IMUQ_D(x) \\
    ((x) + 2) /**< documented on its continuation line */
#ifdef __cplusplus
extern "C" {
#endif
/** documented */
typedef struct {
    int a, b; /**< documents b only */
    /** documented */
    int c;
    int d;
} s_t;
typedef enum { E_A = 0, /**< documented */ E_B = 1 } e_t;
/** documented */
typedef enum {
    F_A, /**< documented */
    F_B, F_C, /**< documents F_C only */
    F_D /**< documented */
} f_t;
/* plain */
int f(int x);
int g(int x); /**< documented */
/** documented */
size_t h(const int *p,
         size_t n);
size_t k(const int *p,
         size_t n); /**< documented */
/** documented */

int spaced(void);
/** a block */
/* then a plain one: breaks the attachment */
int broken(void);
#ifdef __cplusplus
}
#endif
#endif
'''


def test_checker_finds_each_gap() -> None:
    missing = sorted((d.kind, d.name) for d in parse_header(SAMPLE))
    assert missing == sorted([("macro", "IMUQ_B"), ("member", "a"), ("member", "d"), ("enumerator", "E_B"),
                              ("typedef", "e_t"), ("enumerator", "F_B"),
                              ("function", "f"), ("function", "broken")])
