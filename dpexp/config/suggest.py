"""The "did you mean" hints of dpexp's one-line errors.

Every refusal of a name (a group option, a key, a command, a choice-valued field) is one line of the form
``FIELD: 'VALUE' ...; allowed: A, B, C`` or ``FIELD: unknown key; allowed: A, B, C``. :func:`with_hint`
adds the allowed name closest to what was typed (``difflib``'s ratio, at least :data:`CUTOFF`), so all
of them suggest the same way without each message knowing about it.
"""

from __future__ import annotations

import difflib
import re

CUTOFF = 0.6  # difflib.get_close_matches' default: 'suply' -> 'supply' (0.91), 'xyz' -> nothing
_LINE = re.compile(r"^(?P<field>[^:;']+): (?:'(?P<value>[^']*)'|(?P<key>unknown key))(?P<rest>.*?)"
                   r"(?P<allowed>; allowed: )(?P<names>.+)$")
_NAME = re.compile(r"[A-Za-z_][\w.\-/]*")


def closest(word: str, names: list[str]) -> str | None:
    """The name in ``names`` closest to ``word`` (case-insensitive), or None if none is close enough."""
    lower = {n.lower(): n for n in names}
    match = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=CUTOFF)
    return lower[match[0]] if match else None


def _names(text: str) -> list[str]:
    """The names of an ``allowed:`` list (``a, b (note), c``: a, b, c); none if it is not a list of names."""
    names = []
    for item in text.split(", "):
        head = _NAME.match(item.strip())
        if head is None:
            return []
        names.append(head.group(0))
    return names


def with_hint(line: str) -> str:
    """``line`` with ``(did you mean 'NAME'?)`` before its ``; allowed:`` list when a name is close to the
    refused one; unchanged otherwise (no list, nothing close, or the value already allowed)."""
    found = _LINE.match(line)
    if found is None:
        return line
    field, names = found.group("field"), _names(found.group("names"))
    if found.group("key"):  # FIELD is the dotted key; the list holds the names beside its last part
        prefix, _, word = field.rpartition(".")
    else:
        prefix, word = "", found.group("value")
    best = closest(word, names) if word and word not in names else None
    if best is None:
        return line
    guess = f"{prefix}.{best}" if prefix else best
    start = found.start("allowed")
    return f"{line[:start]} (did you mean '{guess}'?){line[start:]}"
