"""Every decpomdp-pso command the README shows composes, validates and builds.

The commands are read from the README's code blocks; a sweep (``-m a=1,2``) is checked
with its first value, and Hydra's own options (launchers, ``--cfg``) are left to Hydra.
Running each study in full would take minutes; building it checks every key, value
and combination the way a run does before its first trial.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli

README = Path(__file__).resolve().parents[1] / "README.md"
COMMAND = re.compile(r"(?:^|\s)(?:\.venv/bin/)?decpomdp-pso\s+(.*)$")


def readme_commands() -> list[str]:
    """Argument strings of every ``decpomdp-pso`` line inside a README code block."""
    commands, in_fence, pending = [], False, ""
    for raw in README.read_text(encoding="utf-8").splitlines():
        if raw.strip().startswith("```"):
            in_fence = not in_fence
            continue
        if not (in_fence or raw.startswith("    ")):
            continue
        line = pending + " " + raw.split(" #", 1)[0].strip() if pending else raw
        line = line.split(" #", 1)[0].rstrip()
        if line.endswith("\\"):
            pending = line[:-1]
            continue
        pending = ""
        match = COMMAND.search(line)
        if match:
            commands.append(match.group(1).strip())
    return commands


def overrides_of(arguments: str) -> list[str] | None:
    """Config overrides of one command line, a sweep's first value; None to skip."""
    words = shlex.split(arguments)
    if "--cfg" in words or any(w.startswith("-") and w != "-m" for w in words):
        return None
    out = []
    for word in words:
        if word == "-m" or word.startswith(("hydra/", "hydra.")):
            continue
        key, _, value = word.partition("=")
        if "," in value and not value.startswith("["):
            value = value.split(",", 1)[0]
        out.append(f"{key}={value}")
    return out


COMMANDS = [c for c in readme_commands() if overrides_of(c) is not None]


def test_the_readme_shows_commands():
    assert len(COMMANDS) >= 15


@pytest.mark.parametrize("arguments", COMMANDS)
def test_readme_command_builds(arguments):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=overrides_of(arguments))
    cli.build(cfg)  # raises ConfigError on anything a run would refuse
