"""Every command the README and the documentation pages show is still a valid one.

The commands are read from the code blocks of README.md and of every page under
docs/ (and from inline code that starts with the command): every ``decpomdp-pso``
line composes, validates and builds; every ``decpomdp-pso-report`` line parses;
every ``make`` target exists and every ``python scripts/...`` script too. A sweep
(``-m a=1,2``) is checked with its first value, and Hydra's own options (launchers,
``--cfg``) are left to Hydra. Running each study in full would take minutes; building
it checks every key, value and combination the way a run does before its first trial.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli
from pso_decpomdp.report import cli as report_cli

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted(
    p for p in (ROOT / "docs").rglob("*.md") if "hooks" not in p.parts
)
COMMAND = re.compile(r"(?:^|\s)(?:\.venv/bin/)?decpomdp-pso\s+(.*)$")
REPORT = re.compile(r"(?:^|\s)(?:\.venv/bin/)?decpomdp-pso-report\s+(.*)$")
MAKE = re.compile(r"^make\s+([\w-]+)")
SCRIPT = re.compile(r"^python\s+(scripts/\S+\.py)")
# Inline code that starts with a command and has no placeholder (<dir>, ..., …).
INLINE = re.compile(
    r"`((?:\.venv/bin/)?decpomdp-pso(?:-report)? (?:[^`<….]|\.(?!\.\.))*)`")


def code_lines(path: Path, inline: bool = True) -> list[str]:
    """The lines of ``path``'s fenced code blocks, comments cut and continuation
    backslashes joined, plus (``inline``) inline code that starts with a command."""
    lines, in_fence, pending = [], False, ""
    for raw in path.read_text(encoding="utf-8").splitlines():
        if raw.strip().startswith("```"):
            in_fence = not in_fence
            continue
        if not in_fence:
            lines.extend(INLINE.findall(raw) if inline else [])
            continue
        line = pending + " " + raw.split(" #", 1)[0].strip() if pending else raw
        line = line.split(" #", 1)[0].rstrip()
        if line.endswith("\\"):
            pending = line[:-1]
            continue
        pending = ""
        lines.append(line.strip())
    return lines


def shown(pattern: re.Pattern, inline: bool = True) -> list[tuple[str, str]]:
    """(page, argument string) of every line of every page that ``pattern`` matches."""
    found = []
    for page in PAGES:
        for line in code_lines(page, inline):
            match = pattern.search(line)
            if match:
                found.append((str(page.relative_to(ROOT)), match.group(1).strip()))
    return found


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


# A command shown on several pages is built once, under the first page that shows it.
COMMANDS = list({c: (p, c) for p, c in reversed(shown(COMMAND))
                 if overrides_of(c) is not None}.values())[::-1]


def test_the_pages_show_commands():
    pages = {page for page, _ in COMMANDS}
    assert len(COMMANDS) >= 30
    assert {"README.md", "docs/usage.md", "docs/problems/dpomdp.md"} <= pages


@pytest.mark.parametrize(("page", "arguments"), COMMANDS)
def test_shown_command_builds(page, arguments):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=overrides_of(arguments))
    cli.build(cfg)  # raises ConfigError on anything a run would refuse


@pytest.mark.parametrize(("page", "arguments"), shown(REPORT, inline=False))
def test_shown_report_command_parses(page, arguments):
    report_cli.parser().parse_args(shlex.split(arguments))  # exits if it is not one


@pytest.mark.parametrize(("page", "arguments"), sorted(set(shown(REPORT))))
def test_named_report_subcommand_exists(page, arguments, capsys):
    # Prose may name a subcommand without its arguments; the name must exist (its
    # --help exits with 0, an unknown name with 2).
    with pytest.raises(SystemExit) as stop:
        report_cli.parser().parse_args([arguments.split()[0], "--help"])
    assert stop.value.code == 0, f"{page}: decpomdp-pso-report {arguments}"


def make_targets() -> set[str]:
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    return set(re.findall(r"^([\w-]+):", text, flags=re.MULTILINE))


@pytest.mark.parametrize(("page", "target"), sorted(set(shown(MAKE))))
def test_shown_make_target_exists(page, target):
    assert target in make_targets(), f"{page}: make {target} is not a Makefile target"


@pytest.mark.parametrize(("page", "script"), sorted(set(shown(SCRIPT))))
def test_shown_script_exists(page, script):
    assert (ROOT / script).is_file(), f"{page}: {script} does not exist"
