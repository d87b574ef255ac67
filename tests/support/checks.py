"""The pass/fail tally of the regression scripts: each check prints ok or FAIL with its
label, and the script exits non-zero when any failed."""
import sys

failures = 0


def expect(label, ok, detail=""):
    global failures
    failures += not ok
    print(f"{'ok  ' if ok else 'FAIL'} {label} {detail}")


def finish():
    sys.exit(1 if failures else 0)
