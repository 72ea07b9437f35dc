"""The registry: the classes the config groups name, read from conf/<group>/*.yaml.

Each YAML of conf/problem, conf/policy and conf/optimizer names its class in
``_target_`` and its schema in its defaults list (``<name>_schema``); nothing else
lists them. A new problem, policy or searcher is therefore its module and its YAML:
the schema, the messages that list options, the display names of the reports and
the contract suites all read this registry. Reading it reads YAML text only; a
class is imported when it is asked for (start-up stays light).
"""

from __future__ import annotations

import importlib.resources
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import yaml

GROUPS = ("problem", "policy", "optimizer")
_PLAIN = re.compile(r"[A-Za-z0-9_.-]+")
_DOCS_REFERENCE = re.compile(r" \(docs/[^)]*\)|, docs/design\.md §\d+")


@dataclass(frozen=True)
class Entry:
    """One option of a config group: its YAML, the class it names, its schema."""

    group: str
    option: str
    target: str
    schema_name: str
    path: Path

    def load(self) -> type:
        """The class (imported now)."""
        from hydra.utils import get_class

        return get_class(self.target)

    @property
    def summary(self) -> str:
        """The YAML's first comment line, one sentence, without a docs/ reference
        (``decpomdp-pso --help`` lists it)."""
        first = self.path.read_text().splitlines()[0]
        if not first.startswith("# "):
            raise ValueError(f"{self.path}: its first line is not a comment")
        return _DOCS_REFERENCE.sub("", first[2:].strip())

    @property
    def display_name(self) -> str:
        """The class's declared ``display_name``, else the option's name."""
        return self.load().display_name or self.option

    def annotations(self, channel: str) -> list[dict[str, str]]:
        """The YAML's ``# <channel>: key=value ...`` lines, each as its words by key
        (values unparsed). Two channels exist: ``test`` (small options for the
        optimizer contract suite) and ``leaderboard`` (a searcher the default study
        takes); comments, so Hydra never sees them as config keys."""
        lines = re.findall(rf"^# {re.escape(channel)}:(.*)$", self.path.read_text(),
                           re.MULTILINE)
        out = []
        for line in lines:
            words = [w.partition("=") for w in line.split()]
            bad = [k for k, sep, _ in words if not sep]
            if bad:
                raise ValueError(f"{self.path}: # {channel}: {bad[0]!r} is not "
                                 "key=value")
            out.append({k: v for k, _, v in words})
        return out


def conf_dir() -> Path:
    """The config directory (conf/ in a checkout, pso_decpomdp/conf when installed)."""
    return Path(str(importlib.resources.files("pso_decpomdp.conf")))


@cache
def entries(group: str) -> dict[str, Entry]:
    """Every option of ``group`` by name, in name order."""
    if group not in GROUPS:
        raise ValueError(f"{group!r} is not a registered group: {', '.join(GROUPS)}")
    out = {}
    for path in sorted((conf_dir() / group).glob("*.yaml")):
        text = yaml.safe_load(path.read_text()) or {}
        schemas = [d for d in text.get("defaults", ())
                   if isinstance(d, str) and d.endswith("_schema")]
        if "_target_" not in text or len(schemas) != 1:
            raise ValueError(f"{path}: needs a _target_ and one <name>_schema default")
        out[path.stem] = Entry(group, path.stem, text["_target_"], schemas[0], path)
    return out


def options(group: str) -> list[str]:
    """The option names of ``group`` (the YAML file stems)."""
    return list(entries(group))


def entry(group: str, option: str) -> Entry:
    """One option; a ValueError lists the options there are."""
    found = entries(group).get(option)
    if found is None:
        raise ValueError(f"{group}={option} is not an option: "
                         f"{', '.join(options(group))}")
    return found


def display_name(group: str, label: str) -> str:
    """'pso' -> 'PSO', 'pso w=0.7' -> 'PSO w=0.7' (the classes' ``display_name``);
    a label that is not an option of ``group`` passes through."""
    head, _, rest = str(label).partition(" ")
    found = entries(group).get(head)
    name = found.display_name if found is not None else head
    return f"{name} {rest}" if rest else name


def options_where(group: str, keep) -> list[str]:
    """The options of ``group`` whose class satisfies ``keep`` (imports them)."""
    return [name for name, e in entries(group).items() if keep(e.load())]


def or_list(names: Sequence[str]) -> str:
    """'a, b or c' for messages."""
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"


def chosen(overrides: Sequence[str]) -> dict[str, set[str]] | None:
    """The options of each group a command line selects, from conf/config.yaml's
    defaults and the overrides (``optimizer=pso,random`` in a sweep: both). None when
    it cannot tell (another config, a group swept by glob() or range()): then every
    option is registered."""
    text = yaml.safe_load((conf_dir() / "config.yaml").read_text())
    top_level = set(text) - {"defaults", "hydra"}
    picks: dict[str, set[str]] = {}
    for item in text.get("defaults", ()):
        if isinstance(item, dict):
            for key, value in item.items():
                if key in GROUPS:
                    picks[key] = {str(value)}
    for arg in overrides:
        if arg.startswith(("--config-name", "-cn", "--config-path", "-cp",
                           "--config-dir", "-cd")):
            return None
        key, sep, value = arg.lstrip("+~").partition("=")
        if arg.startswith("-") or not (sep or arg.startswith("~")):
            continue  # a flag (--cfg job, -m) or a flag's value
        if key.startswith("hydra.searchpath"):
            return None  # other config directories may choose options
        if key not in GROUPS:
            if "." not in key and key not in top_level:
                return None  # another group (+cell=, tuned=) may choose options
            continue
        names = value.split(",")
        if not all(_PLAIN.fullmatch(n) for n in names):
            return None
        picks[key] = set(names)
    # An option's YAML may choose another group's option (optimizer=jesp takes
    # policy=tabular by ``override /policy@_global_.policy: tabular``).
    for group in GROUPS:
        for option in sorted(picks.get(group, ())):
            found = entries(group).get(option)
            if found is not None:
                for other, value in _overrides(found.path):
                    picks.setdefault(other, set()).add(value)
    return picks


def _overrides(path: Path) -> list[tuple[str, str]]:
    """(group, option) pairs a YAML's defaults list overrides."""
    text = yaml.safe_load(path.read_text()) or {}
    out = []
    for item in text.get("defaults", ()):
        if isinstance(item, dict):
            for key, value in item.items():
                match = re.fullmatch(r"override /(\w+)(@\S+)?", str(key))
                if match and match.group(1) in GROUPS:
                    out.append((match.group(1), str(value)))
    return out
