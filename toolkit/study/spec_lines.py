"""Where every key of a TOML document is written (``tomllib`` gives values, not lines): for FILE:LINE messages.

Paths are tuples of keys and array-of-table indices, e.g. ``("maneuvers", 1, "amplitude_deg")`` for the key in
the second ``[[maneuvers]]`` block. Multi-line arrays and inline tables are attributed to the line of the key that
opens them; multi-line strings are skipped.
"""

from __future__ import annotations

KeyPath = tuple[str | int, ...]


def _strip_comment(line: str) -> str:
    out, quote = [], ""
    for ch in line:
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            break
        out.append(ch)
    return "".join(out)


def _bracket_delta(text: str) -> int:
    depth, quote = 0, ""
    for ch in text:
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
    return depth


def _split_key(text: str) -> list[str]:
    parts, cur, quote = [], [], ""
    for ch in text:
        if quote:
            if ch == quote:
                quote = ""
            else:
                cur.append(ch)
        elif ch in "\"'":
            quote = ch
        elif ch == ".":
            parts.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur).strip())
    return parts


def _split_assignment(text: str) -> tuple[str, str] | None:
    quote = ""
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch == "=":
            return text[:i], text[i + 1:]
    return None


def key_lines(text: str) -> dict[KeyPath, int]:
    """Line number (1-based) of every table header and key in ``text``."""
    lines: dict[KeyPath, int] = {}
    aot: dict[KeyPath, int] = {}
    table: KeyPath = ()
    depth = 0
    in_string = False

    def resolve(names: list[str]) -> KeyPath:
        path: KeyPath = ()
        for name in names:
            path = (*path, name)
            if path in aot:
                path = (*path, aot[path])
        return path

    for lineno, raw in enumerate(text.splitlines(), start=1):
        if in_string:
            if raw.count('"""') % 2 == 1 or raw.count("'''") % 2 == 1:
                in_string = False
            continue
        if depth > 0:
            depth += _bracket_delta(_strip_comment(raw))
            continue
        s = _strip_comment(raw).strip()
        if not s:
            continue
        if s.startswith("[["):
            names = _split_key(s[2: s.find("]]")])
            base = (*resolve(names[:-1]), names[-1])
            aot[base] = aot.get(base, -1) + 1
            table = (*base, aot[base])
            lines[base] = lines.get(base, lineno)
            lines[table] = lineno
        elif s.startswith("["):
            table = resolve(_split_key(s[1: s.find("]")]))
            lines[table] = lineno
        else:
            parts = _split_assignment(s)
            if parts is None:
                continue
            key, value = parts
            path = table + tuple(_split_key(key))
            lines[path] = lineno
            if value.count('"""') % 2 == 1 or value.count("'''") % 2 == 1:
                in_string = True
            depth = max(0, _bracket_delta(value))
    return lines


def line_of(lines: dict[KeyPath, int], path: KeyPath) -> int | None:
    """The line of ``path`` or of its nearest enclosing key/table; None when nothing encloses it."""
    p = tuple(path)
    while p:
        if p in lines:
            return lines[p]
        p = p[:-1]
    return None
