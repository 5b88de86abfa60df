"""Rewrite dvc.yaml's code deps to what each stage runs: ``python -m tests.stage_deps``.

Each stage's ``traversa/...`` deps become the import closure of its command (a notebook's
imports, a ``traversa`` subcommand with its ``--section``, a ``python -m`` module, with the
package ``__init__`` files those imports run), the
same closure ``tests/test_layout.py`` checks; other deps (data, notebooks) and the rest of
the file are kept as written. Run it after changing what a stage imports.
"""

from __future__ import annotations

from tests.test_layout import PACKAGE, ROOT, closure, stage_entry_files, stages


def rewrite() -> bool:
    """Rewrite dvc.yaml in place; whether anything changed."""
    path = ROOT / "dvc.yaml"
    text = path.read_text()
    lines, out, i, stage = text.split("\n"), [], 0, None
    known = stages()
    while i < len(lines):
        line = lines[i]
        if line.startswith("  ") and not line.startswith("   ") and line.rstrip().endswith(":"):
            stage = line.strip()[:-1]
        if line == "    deps:" and stage in known:
            out.append(line)
            i += 1
            block = []
            while i < len(lines) and lines[i].startswith("      - "):
                block.append(lines[i])
                i += 1
            keep = [b for b in block if not b.strip()[2:].startswith("traversa/")]
            files = closure(stage_entry_files(known[stage]))
            need = sorted(str(p.relative_to(ROOT)) for p in files if p.is_relative_to(PACKAGE))
            out += keep + [f"      - {n}" for n in need]
            continue
        out.append(line)
        i += 1
    new = "\n".join(out)
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    print("dvc.yaml rewritten" if rewrite() else "dvc.yaml already lists what each stage runs")
