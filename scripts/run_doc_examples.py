#!/usr/bin/python3
"""Runs every shell example of the manual against the built program, so the manual cannot
drift from the code (ctest `docs.examples`).

Every ```sh block of docs/**/*.md runs with bash -euo pipefail (a ```python block with
/usr/bin/python3 and the build's module on PYTHONPATH), the blocks of one page in
order in one scratch directory (where build/, instances/, bench/, docs/ and scripts/ are
links into the project, build/ to BUILD), each with a time limit. A block preceded by
`<!-- no-run: REASON -->` is not run (a long study, a cluster script) and is counted with
its reason. A block followed by `<!-- output -->` and a ```text block must print that
text, wall times ("0.004 s") aside.

Usage: run_doc_examples.py BUILD [PAGE...]"""
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIME_LIMIT = 120
SECONDS = re.compile(r"\b\d+(\.\d+)?(e-?\d+)? (s|ms|µs)\b")


def blocks(page: Path):
    """(line, language, code, expected output or None, no-run reason or None) per block."""
    lines = page.read_text().split("\n")
    out, k = [], 0
    while k < len(lines):
        if lines[k].strip() in ("```sh", "```python"):
            language = lines[k].strip()[3:]
            start = k + 1
            reason = None
            j = k - 1
            while j >= 0 and not lines[j].strip():
                j -= 1
            match = re.match(r"<!-- no-run: (.*) -->", lines[j].strip()) if j >= 0 else None
            if match:
                reason = match.group(1)
            k += 1
            code = []
            while lines[k].strip() != "```":
                code.append(lines[k])
                k += 1
            expected = None
            rest = [line for line in lines[k + 1:k + 4]]
            if rest and rest[0].strip() == "" and len(rest) > 1:
                rest = rest[1:]
            if rest and rest[0].strip() == "<!-- output -->":
                m = k + 1
                while lines[m].strip() != "```text":
                    m += 1
                n = m + 1
                text = []
                while lines[n].strip() != "```":
                    text.append(lines[n])
                    n += 1
                expected = "\n".join(text)
            out.append((start, language, "\n".join(code), expected, reason))
        k += 1
    return out


def normalise(text: str) -> str:
    return SECONDS.sub("T s", text).rstrip()


def main(build: Path, pages) -> int:
    build = build.resolve()
    ran = skipped = failed = compared = 0
    reasons = []
    for page in pages:
        found = blocks(page)
        if not found:
            continue
        with tempfile.TemporaryDirectory(prefix="platoon-docs-") as scratch:
            work = Path(scratch)
            (work / "build").symlink_to(build)
            for name in ("instances", "bench", "docs", "scripts", "study"):
                (work / name).symlink_to(ROOT / name)
            for line, language, code, expected, reason in found:
                where = f"{page.relative_to(ROOT)}:{line}"
                if reason:
                    skipped += 1
                    reasons.append(f"{where}: {reason}")
                    continue
                try:
                    command = ["bash", "-euo", "pipefail", "-c", code] if language == "sh" else \
                        ["/usr/bin/python3", "-c", code]
                    env = dict(os.environ, PYTHONPATH=str(build / "python"), MPLBACKEND="Agg")
                    done = subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=TIME_LIMIT,
                                          env=env)
                except subprocess.TimeoutExpired:
                    print(f"FAIL {where}: still running after {TIME_LIMIT} s\n{code}", file=sys.stderr)
                    failed += 1
                    continue
                ran += 1
                if done.returncode != 0:
                    failed += 1
                    print(f"FAIL {where}: exit status {done.returncode}\n{code}\n--- stderr:\n{done.stderr}",
                          file=sys.stderr)
                elif expected is not None:
                    compared += 1
                    if normalise(done.stdout) != normalise(expected):
                        failed += 1
                        print(f"FAIL {where}: printed\n{done.stdout}\n--- the manual shows\n{expected}", file=sys.stderr)
    for r in reasons:
        print(f"not run: {r}")
    print(f"{ran} passed, {failed} failed ({compared} outputs compared; {skipped} blocks marked no-run)")
    return 1 if failed or ran == 0 else 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    chosen = [Path(p).resolve() for p in sys.argv[2:]] or sorted((ROOT / "docs").rglob("*.md"))
    sys.exit(main(Path(sys.argv[1]), chosen))
