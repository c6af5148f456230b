#!/usr/bin/python3
"""Builds the manual: copies docs/ into BUILD/docs-src, writes the generated pages from the
built program (every subcommand's flags, the solver options from the registry) and the
tutorials executed to Markdown, then runs `mkdocs build --strict` into BUILD/site.

Usage: build_docs.py BUILD   (`make docs`; run from anywhere)"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = [["generate"], ["solve"], ["evaluate"], ["export-nfg"], ["study"], ["merge"], ["analyze", "dynamics"],
               ["search-worst"], ["solvers"]]
TUTORIALS = ["01-first-steps", "02-a-study-of-your-own", "03-fleets-dynamics-logit"]


def run(*args, **kwargs):
    return subprocess.run(args, check=True, capture_output=True, text=True, **kwargs).stdout


W_STAR = re.compile(r"\bW\*")


def escape_w_star(text: str) -> str:
    """W* (the social optimum) as Markdown that shows it: Python-Markdown pairs two W* of a
    paragraph into emphasis. Code blocks and inline code are left as they are."""
    out, fenced = [], False
    for line in text.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        if not fenced:
            parts = line.split("`")
            line = "`".join(W_STAR.sub(r"W\\*", p) if k % 2 == 0 else p for k, p in enumerate(parts))
        out.append(line)
    return "\n".join(out)


def command_flags(platoon: Path) -> str:
    out = []
    for sub in SUBCOMMANDS:
        text = run(str(platoon), *sub, "--help")
        # CLI11's usage line names the binary by its path: the manual says `platoon`.
        text = re.sub(r"^Usage: \S*platoon", "Usage: platoon", text, flags=re.M)
        out.append(f"### `platoon {' '.join(sub)}`\n\n```text\n{text.rstrip()}\n```\n")
    return "\n".join(out)


def main(build: Path) -> int:
    platoon = build / "platoon"
    if not platoon.exists():
        sys.exit(f"build_docs: {platoon} missing: build the command first (make docs does)")
    stage = build / "docs-src"
    if stage.exists():
        shutil.rmtree(stage)
    shutil.copytree(ROOT / "docs", stage / "docs")
    config = (ROOT / "mkdocs.yml").read_text()
    (stage / "mkdocs.yml").write_text(config)
    docs = stage / "docs"
    command = docs / "reference" / "command.md"
    command.write_text(command.read_text() + command_flags(platoon))
    (docs / "reference" / "solvers.md").write_text(run(str(platoon), "solvers", "--format", "markdown"))
    env = dict(os.environ, PYTHONPATH=str((build / "python").resolve()), MPLBACKEND="Agg")
    for name in TUTORIALS:
        run("/usr/bin/python3", "-m", "nbconvert", "--to", "markdown", "--execute",
            "--ExecutePreprocessor.timeout=600", "--output-dir", str(docs / "tutorials"),
            str(ROOT / "docs" / "tutorials" / f"{name}.ipynb"), env=env)
    for page in docs.rglob("*.md"):
        page.write_text(escape_w_star(page.read_text()))
    site = build / "site"
    done = subprocess.run(["mkdocs", "build", "--strict", "--clean", "-f", str(stage / "mkdocs.yml"), "-d",
                           str(site.resolve())], capture_output=True, text=True)
    sys.stderr.write(done.stderr)
    if done.returncode != 0:
        print("build_docs: mkdocs --strict failed (see above)", file=sys.stderr)
        return 1
    print(f"build_docs: the manual is in {site}/index.html")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1])))
