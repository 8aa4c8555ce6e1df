"""Strings from outside (a device's board name, TEXT lines, log messages; comments and names read from files) are
data: before they reach a file, a comment or a terminal, control and format characters are escaped -- C0/C1
controls (ESC, CR, LF, BEL, ...), DEL, bidirectional overrides and other invisible format characters, line and
paragraph separators, lone surrogates -- as \\xNN / \\uNNNN, and the length is bounded. So a device can neither
forge a line of a log (a newline in a board name) nor drive the terminal (ESC sequences: clear screen, colours,
the window title)."""
from __future__ import annotations

import unicodedata

MAX_CHARS = 300  # a device's TEXT payload is at most 255 bytes; a board name 16
_ESCAPED = {"Cc", "Cf", "Zl", "Zp", "Cs"}


def _escape(ch: str) -> str:
    o = ord(ch)
    return f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"


def clean(text: str, limit: int = MAX_CHARS) -> str:
    """text with every control/format character escaped, cut to limit characters (then '...(+N)' says how many
    more there were). Printable text (any script) is unchanged; clean(clean(s)) == clean(s) for short s."""
    out = "".join(_escape(c) if unicodedata.category(c) in _ESCAPED else c for c in text)
    if len(out) > limit:
        return out[:limit] + f"...(+{len(out) - limit})"
    return out
