"""Fail unless the staleness tests ran (none skipped) in a pytest JUnit XML report.

Usage: ``python .ci/staleness_ran.py junit.xml``. The staleness tests are those of the modules
and tests below (``module`` or ``module::test-name prefix``); each entry must have at least one
test case, and no case of them may be skipped.
"""

import sys
import xml.etree.ElementTree as ET

STALENESS = ("test_committed_certificates", "test_committed_reports", "test_symbolic_document",
             "test_report_reproducible", "test_workspace::test_shipped_schemas_are_current")


def _entry(module: str, name: str) -> str | None:
    for e in STALENESS:
        mod, _, prefix = e.partition("::")
        if mod == module and name.startswith(prefix):
            return e
    return None


def main(path: str) -> int:
    cases = ET.parse(path).getroot().iter("testcase")
    ran = dict.fromkeys(STALENESS, 0)
    bad = []
    for case in cases:
        mod, name = case.get("classname", "").rsplit(".", 1)[-1], case.get("name", "")
        entry = _entry(mod, name)
        if entry is None:
            continue
        if case.find("skipped") is not None:
            bad.append(f"{mod}::{name} skipped")
        else:
            ran[entry] += 1
    bad += [f"{m}: no test ran" for m, n in ran.items() if n == 0]
    for line in bad:
        print(f"staleness test not run: {line}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
