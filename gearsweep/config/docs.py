"""Regenerate the key reference in ``docs/study-file.md``: ``python -m gearsweep.config.docs``.

The text between the marker lines is replaced by :func:`study_file_reference`; the rest of
the file (the hand-written introduction) is kept. ``--check`` only reports whether the file is
up to date (exit code 1 if not).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from gearsweep.config.reference import study_file_reference

BEGIN = "<!-- BEGIN GENERATED: study-file keys -->"
END = "<!-- END GENERATED: study-file keys -->"
#: docs/study-file.md of the source tree
STUDY_FILE_DOC = Path(__file__).resolve().parents[2] / "docs" / "study-file.md"


def generated_part(text: str) -> str:
    """The text between the marker lines (without them); ValueError if they are missing."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"the marker lines {BEGIN!r} and {END!r} are missing")
    return text[start + len(BEGIN) : end].strip("\n") + "\n"


def with_reference(text: str) -> str:
    """``text`` with the part between the markers replaced by the current reference."""
    generated_part(text)  # the markers must be there
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{study_file_reference()}{END}{tail}"


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite (or with ``--check`` compare) the generated part of the study-file doc."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("path", nargs="?", type=Path, default=STUDY_FILE_DOC)
    parser.add_argument("--check", action="store_true", help="only check, write nothing")
    args = parser.parse_args(argv)
    text = args.path.read_text(encoding="utf-8")
    new = with_reference(text)
    if args.check:
        if new != text:
            print(f"{args.path}: the key reference is out of date", file=sys.stderr)
            return 1
        return 0
    if new != text:
        args.path.write_text(new, encoding="utf-8")
        print(f"{args.path}: key reference rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
