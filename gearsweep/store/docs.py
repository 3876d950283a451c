"""``docs/store.md`` from the layout: the reference tables between two marker lines.

Run ``python -m gearsweep.store.docs`` to rewrite the generated part of ``docs/store.md`` in
place; ``tests/test_store.py`` fails when the file and the layout differ.
"""

from __future__ import annotations

import sys
from pathlib import Path

from gearsweep.store.layout import GROUPS, SCHEMA_VERSION, GroupSpec

BEGIN = "<!-- BEGIN GENERATED: store layout -->"
END = "<!-- END GENERATED: store layout -->"
DOC = Path(__file__).resolve().parents[2] / "docs" / "store.md"


def _shape(dims: tuple[str, ...]) -> str:
    return "()" if not dims else "(" + ", ".join(dims) + ")"


def _group(spec: GroupSpec) -> list[str]:
    title = f"`/{spec.path}`" if spec.path else "root `/`"
    out = [f"### {title}", "", spec.description[:1].upper() + spec.description[1:] + ".", ""]
    if spec.attrs:
        out += ["| attribute | kind | meaning |", "|---|---|---|"]
        out += [f"| `{a.name}` | {a.kind} | {a.description} |" for a in spec.attrs]
        out.append("")
    if spec.datasets:
        out += ["| dataset | dtype | shape | units | meaning |", "|---|---|---|---|---|"]
        for d in spec.datasets:
            notes = []
            if d.when:
                notes.append(f"only with {d.when.replace('_', ' ')}")
            if d.scale:
                notes.append("dimension scale")
            if d.codes:
                notes.append(f"attribute `{d.codes}_codes`")
            extra = f" ({'; '.join(notes)})" if notes else ""
            units = d.units.replace("{", "&lt;").replace("}", "&gt;")
            out.append(
                f"| `{d.path}` | {d.dtype} | {_shape(d.dims)} | {units} | {d.description}{extra} |"
            )
        out.append("")
    return out


def store_reference() -> str:
    """The generated Markdown reference of the layout (schema version, every group)."""
    lines = [f"Schema version **{SCHEMA_VERSION}**.", ""]
    for spec in GROUPS:
        lines += _group(spec)
    return "\n".join(lines).rstrip() + "\n"


def replace_generated(text: str, generated: str) -> str:
    """``text`` with the part between the markers replaced by ``generated``."""
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{generated}{END}{tail}"


def generated_part(text: str) -> str:
    return text.partition(BEGIN)[2].partition(END)[0].lstrip("\n")


def main() -> None:
    DOC.write_text(replace_generated(DOC.read_text(encoding="utf-8"), store_reference()))
    print(f"wrote {DOC}", file=sys.stderr)


if __name__ == "__main__":
    main()
