# Shared fixtures of the Python module's tests: the command they compare against, the
# shipped instances, a runner for `platoon ...`. ctest sets PLATOON_BINARY, PLATOON_SOURCE_DIR
# and PYTHONPATH (the build tree's python/); run by hand the same way, with /usr/bin/python3.
import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("PLATOON_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("PLATOON_BINARY", str(SOURCE / "build" / "platoon"))
INSTANCES = sorted((SOURCE / "instances").glob("*.json"))


class Command:
    """`platoon ARGS...`: exit status, stdout and stderr."""

    def __call__(self, *args, stdin=None):
        done = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, input=stdin)
        return done.returncode, done.stdout, done.stderr

    def json(self, *args):
        status, out, err = self(*args)
        assert status in (0, 3), err
        return json.loads(out)

    def error(self, *args):
        """The message of a refused command, without its "platoon: " prefix."""
        status, out, err = self(*args)
        assert status == 2, (status, out, err)
        assert out == ""
        first = err.splitlines()[0]
        assert first.startswith("platoon: ")
        return first[len("platoon: "):]


@pytest.fixture(scope="session")
def command():
    return Command()


def without_seconds(value):
    """A document with every `seconds` member dropped: the only figure two identical solves
    do not share."""
    if isinstance(value, dict):
        return {k: without_seconds(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [without_seconds(v) for v in value]
    return value


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under ctest (PLATOON_FAIL_ON_SKIP=1) a skipped test is a failure: the default build
    has every engine, so nothing here has a reason to skip."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("PLATOON_FAIL_ON_SKIP") == "1":
        report.outcome = "failed"
        report.longrepr = f"skipped under ctest, which forbids skips: {report.longrepr}"
