#!/usr/bin/env python3
"""Regenerate the claims table of docs/reproduction.md from a reproduce run.

Usage: python scripts/claims_table.py RESULTS_DIR  (the --out of `flexjoint reproduce`)
Replaces the table under the "## Claims: ..." heading with the verdicts and numbers of
RESULTS_DIR/claims.json, so that the docs show exactly what the command produced.
"""

import json
import re
import sys
from pathlib import Path


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(results: str) -> int:
    claims = json.loads((Path(results) / "claims.json").read_text())
    doc = Path(__file__).resolve().parents[1] / "docs" / "reproduction.md"
    text = doc.read_text()
    held = sum(1 for c in claims if c["holds"])
    rows = [
        "| scenario | claim | published | criterion | ours | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for c in sorted(claims, key=lambda c: (c["scenario"], c["claim"])):
        crit = c["criterion"].replace("|", "\\|")
        verdict = "holds" if c["holds"] else "**does not hold**"
        rows.append(
            f"| {c['scenario']} | {c['claim']} | {c['published']} | `{crit}` | "
            f"{fmt(c['value'])} | {verdict} |"
        )
    table = "\n".join(rows)
    pattern = re.compile(r"## Claims: \d+ of \d+ hold\n\n(\|.*\n)+")
    if not pattern.search(text):
        sys.stderr.write(
            "claims_table: no '## Claims: N of M hold' table in docs/reproduction.md\n"
        )
        return 2
    text = pattern.sub(f"## Claims: {held} of {len(claims)} hold\n\n{table}\n", text, count=1)
    doc.write_text(text)
    print(f"{held} of {len(claims)} claims hold; table written to {doc}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        raise SystemExit(2)
    raise SystemExit(main(sys.argv[1]))
