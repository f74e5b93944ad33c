#!/usr/bin/env python3
"""The README's command table is complete and true: it lists exactly the commands `demlab --help`
lists, and every option a row names is one that `demlab CMD --help` declares.

usage: readme_commands_test.py README.md DEMLAB_BINARY   (exit 0 = pass)"""
import re
import subprocess
import sys

readme, demlab = sys.argv[1], sys.argv[2]
failures = []


def name_of(synopsis):
    """the command's words: the leading lower-case words ("gap selftest" of "gap selftest --scenario ...")"""
    words = []
    for w in synopsis.split():
        if not re.fullmatch(r"[a-z][a-z-]*", w):
            break
        words.append(w)
    return " ".join(words)


helped = subprocess.run([demlab, "--help"], capture_output=True, text=True)
if helped.returncode != 0:
    print("demlab --help: exit %d: %s" % (helped.returncode, helped.stderr))
    sys.exit(1)
listed = [name_of(l.strip()) for l in helped.stdout.split("\n") if re.match(r"  \S", l)]
if len(listed) < 5:
    print("demlab --help lists %d commands: %s" % (len(listed), helped.stdout))
    sys.exit(1)

text = open(readme, encoding="utf-8").read()
m = re.search(r"^## Commands\n(.*?)(?=^## )", text, re.S | re.M)
if not m:
    print("README.md has no '## Commands' section")
    sys.exit(1)
rows = {}
for line in m.group(1).split("\n"):
    cell = re.match(r"\| `demlab ([^`]*)` \|", line)
    if cell:
        synopsis = cell.group(1).replace("\\|", "|")
        rows[name_of(synopsis)] = synopsis

for c in listed:
    if c not in rows:
        failures.append("`demlab %s` is in demlab --help but not in the README's command table" % c)
for c in rows:
    if c not in listed:
        failures.append("the README's command table has `demlab %s`, which demlab --help does not list" % c)
for c, synopsis in rows.items():
    if c not in listed:
        continue
    h = subprocess.run([demlab] + c.split() + ["--help"], capture_output=True, text=True)
    if h.returncode != 0:
        failures.append("demlab %s --help: exit %d" % (c, h.returncode))
        continue
    for opt in re.findall(r"(?<![\w-])(--[a-zA-Z][\w-]*|-[a-zA-Z])\b", synopsis):
        if not re.search(r"(?<![\w-])" + re.escape(opt) + r"\b", h.stdout):
            failures.append("the README's `demlab %s` names %s, which `demlab %s --help` does not declare" % (c, opt, c))

for f in failures:
    print("FAIL: " + f)
print("checked %d commands of demlab --help against %d README rows" % (len(listed), len(rows)))
print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
sys.exit(1 if failures else 0)
