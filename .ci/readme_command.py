"""Prints one of the two commands of README.md's "## Quick start" section.

Usage: python3 .ci/readme_command.py main|test
The commands are the first line of the first and second ```sh blocks.
"""

import re
import sys
from pathlib import Path

text = Path(__file__).resolve().parent.parent.joinpath("README.md").read_text()
section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
blocks = re.findall(r"```(?:sh|bash)\n(.*?)\n```", section, re.S)
if len(blocks) != 2:
    sys.exit(f"README.md: expected exactly two ```sh blocks in '## Quick start', found {len(blocks)}")
print(blocks[{"main": 0, "test": 1}[sys.argv[1]]].strip())
