#!/usr/bin/env python3
"""Which failed sanitizer tests failed only because LeakSanitizer's tracer crashed.

LSan's exit-time stop-the-world tracer sometimes segfaults ("Tracer caught signal 11" then "LeakSanitizer
has encountered a fatal error"; google/sanitizers#1353) after the test itself passed: no leak report, and
no `leak:` suppression can help. scripts/test-sanitize.sh reruns exactly those tests once.

Usage: tracer_crash_retry.py JUNIT_XML   (ctest --output-junit)
Prints a ctest -R regex of the retryable tests and exits 0 when every failure is one; otherwise names
the other failures on stderr and exits 1 (nothing is retried: a real failure stays red).
"""
import re
import sys
import xml.etree.ElementTree as ET

CRASH = ("Tracer caught signal 11", "LeakSanitizer has encountered a fatal error")
# Any of these means something else went wrong too: not retried.
OTHER = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer: detected", "runtime error:", "[  FAILED  ]",
         "SUMMARY: UndefinedBehaviorSanitizer")


def main() -> int:
    root = ET.parse(sys.argv[1]).getroot()
    retry, other = [], []
    for case in root.iter("testcase"):
        if case.get("status") not in ("fail", "failed") and case.find("failure") is None:
            continue
        text = "".join(e.text or "" for e in case.iter() if e.tag in ("system-out", "failure"))
        text += "".join((e.get("message") or "") for e in case.iter("failure"))
        name = case.get("name", "")
        if all(s in text for s in CRASH) and not any(s in text for s in OTHER):
            retry.append(name)
        else:
            other.append(name)
    if other:
        print("not a tracer crash: " + ", ".join(other), file=sys.stderr)
        return 1
    if not retry:
        print("no failed test in " + sys.argv[1], file=sys.stderr)
        return 1
    print("^(" + "|".join(re.escape(n) for n in retry) + ")$")
    return 0


if __name__ == "__main__":
    sys.exit(main())
