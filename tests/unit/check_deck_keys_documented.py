#!/usr/bin/python3
"""Every key the deck reader accepts (each allow_only list in solver/io/deck_*.cpp)
appears in docs/decks.md, as an identifier inside a code span or a section header.
Usage: check_deck_keys_documented.py SOURCE_ROOT
"""
import glob
import re
import sys

root = sys.argv[1]
source = "".join(open(f).read() for f in sorted(glob.glob(f"{root}/solver/io/deck_*.cpp")))
doc = open(f"{root}/docs/decks.md").read()
keys = set()
for allowed in re.findall(r"allow_only\(\{([^}]*)\}\)", source) + re.findall(
        r"std::vector<std::string> sections\{([^}]*)\}", source):
    keys.update(re.findall(r'"([^"]+)"', allowed))
documented = set()
for span in re.findall(r"`([^`]+)`", doc) + re.findall(r"^#+ (.*)$", doc, flags=re.M):
    documented.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", span))
missing = sorted(keys - documented)
print(f"{len(keys)} keys accepted by the reader; {len(keys) - len(missing)} documented in docs/decks.md")
for key in missing:
    print(f"FAIL: key '{key}' is accepted but not documented")
sys.exit(1 if missing or not keys else 0)
