"""Loader of MADP ``.dpomdp`` files into a :class:`TabularDecPOMDP`.

Follows the MADP toolbox grammar and semantics as summarized in
the MADP toolbox documentation: a fixed-order preamble (agents, discount, values,
states, start, actions, observations), then T/O/R entries in any order with names,
indices and ``*`` wildcards. T and O entries assign (later lines overwrite); an R line
``R: ja : s : * : * : r`` sets R(s, ja), any other R form adds the expectation
T(s'|s,ja) [* O(jo|ja,s')] * r using T and O as parsed so far. Every error names the
line and the offending token.

Checks beyond the grammar: numbers are ASCII and finite, every probability lies in
[0, 1] and every distribution (start, T rows, O rows) sums to 1 within
``PROBABILITY_TOLERANCE``, the discount lies in (0, 1], names are unique, and the
declared sizes are checked against the memory limit (``pso_decpomdp.rundir.limits``)
before
any table is allocated.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides
from pso_decpomdp.rundir import limits

PROBABILITY_TOLERANCE = 1e-6
_KEYWORD = re.compile(r"^([A-Za-z]+)\s*(include|exclude)?\s*:(.*)$")
_RESERVED = {"agents", "discount", "values", "states", "actions", "observations"}
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_COUNT = re.compile(r"[0-9]+")  # str.isdigit() also accepts '²' and other scripts
_TOKEN_SHOWN = 60  # characters of an offending token quoted in a message
_BYTES_PER_NAME = 120  # a name string and its index entry
_BYTES_PER_T_ENTRY = 120  # one sparse transition entry while parsing (dict slot)
_MAX_T_ENTRIES = 20_000_000  # beyond this, parsing alone takes minutes


def _shown(token: str) -> str:
    if len(token) <= _TOKEN_SHOWN:
        return repr(token)
    return f"{token[:_TOKEN_SHOWN]!r}... ({len(token):,} characters)"


class DpomdpError(ValueError):
    """A malformed ``.dpomdp`` file; the message names the file, line and token."""

    def __init__(self, source: str, line: int | None, token: str | None, message: str):
        where = f"{source}, line {line}" if line is not None else source
        at = f" (at {_shown(token)})" if token is not None else ""
        if len(message) > 4 * _TOKEN_SHOWN:  # a message quoting file content
            message = message[: 4 * _TOKEN_SHOWN] + "..."
        super().__init__(f"{where}: {message}{at}")
        self.line, self.token = line, token


class _Lines:
    """Non-empty lines with comments cut, keeping their 1-based line numbers."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.items: list[tuple[int, str]] = []
        # Lines end at "\n" only, as editors count them (splitlines() would also
        # break at \x85, \u2028, form feeds, ...).
        raw_lines = text.split("\n")
        for number, raw in enumerate(raw_lines, start=1):
            line = raw.split("#", 1)[0].strip()
            if line:
                self.items.append((number, line))
        self.pos = 0
        self.check = True
        self.last_line = len(raw_lines) - (text.endswith("\n") and len(raw_lines) > 1)

    def error(self, line: int | None, token: str | None, message: str) -> DpomdpError:
        return DpomdpError(self.source, line, token, message)

    def peek(self) -> tuple[int, str] | None:
        return self.items[self.pos] if self.pos < len(self.items) else None

    def next(self, what: str) -> tuple[int, str]:
        if self.pos >= len(self.items):
            raise self.error(self.last_line, None, f"file ends while reading {what}")
        item = self.items[self.pos]
        self.pos += 1
        return item


def _number(lines: _Lines, line: int, token: str) -> float:
    if _NUMBER.fullmatch(token) is None:
        raise lines.error(line, token, "expected a number")
    value = float(token)
    if not np.isfinite(value):
        raise lines.error(line, token, "number out of float range")
    return value


def _numbers(lines: _Lines, line: int, text: str, count: int, what: str) -> np.ndarray:
    tokens = text.split()
    if len(tokens) != count:
        raise lines.error(
            line, text, f"{what} needs {count} numbers, got {len(tokens)}"
        )
    return np.array([_number(lines, line, t) for t in tokens])


def _elements(
    lines: _Lines, line: int, text: str, what: str
) -> tuple[int | None, tuple[str, ...]]:
    """(count, names) of a declaration: ``5`` -> (5, '0'..'4'); names -> names.

    Refuses a count too large to hold and a name given twice.
    """
    tokens = text.split()
    if len(tokens) == 1 and _COUNT.fullmatch(tokens[0]):
        n = int(tokens[0])
        try:
            limits.check_size(f"{n:,} {what}", n * _BYTES_PER_NAME)
        except limits.SizeError as err:
            raise lines.error(line, tokens[0], str(err)) from None
        return n, tuple(str(i) for i in range(n))
    seen: set[str] = set()
    for token in tokens:
        if token in seen:
            raise lines.error(line, token, f"{what}: the name {_shown(token)} is "
                              "declared twice")
        seen.add(token)
    return None, tuple(tokens)


class _Index:
    """Resolves one kind of element (states, one agent's actions) by name or index."""

    def __init__(self, kind: str, names: tuple[str, ...], lines: _Lines):
        self.kind, self.names, self.lines = kind, names, lines
        self.lookup = {name: i for i, name in enumerate(names)}
        self.all = list(range(len(names)))

    def resolve(self, line: int, token: str) -> list[int]:
        if token == "*":
            return self.all
        if _COUNT.fullmatch(token):
            i = int(token)
            if i >= len(self.names):
                raise self.lines.error(
                    line,
                    token,
                    f"{self.kind} index {i} out of range (0..{len(self.names) - 1})",
                )
            return [i]
        if token in self.lookup:
            return [self.lookup[token]]
        raise self.lines.error(line, token, f"no {self.kind} is named {_shown(token)}")


class _Joint:
    """Resolves a joint action or joint observation field to joint indices."""

    def __init__(self, kind: str, per_agent: list[_Index], lines: _Lines):
        self.kind, self.per_agent, self.lines = kind, per_agent, lines
        self.sizes = tuple(len(p.names) for p in per_agent)
        self.total = int(np.prod(self.sizes))
        self.strides = strides(self.sizes)
        self.all = list(range(self.total))
        self.cache: dict[str, list[int]] = {}

    def resolve(self, line: int, text: str) -> list[int]:
        cached = self.cache.get(text)
        if cached is not None:
            return cached
        tokens = text.split()
        n = len(self.per_agent)
        if tokens == ["*"] or tokens == ["*"] * n:
            result = self.all
        elif len(tokens) == n:
            choices = [p.resolve(line, t) for p, t in zip(self.per_agent, tokens)]
            result = [
                sum(c * m for c, m in zip(combo, self.strides))
                for combo in product(*choices)
            ]
        elif len(tokens) == 1 and _COUNT.fullmatch(tokens[0]):  # one joint index
            i = int(tokens[0])
            if i >= self.total:
                raise self.lines.error(
                    line,
                    tokens[0],
                    f"joint {self.kind} index {i} out of range ({self.total} joint "
                    f"{self.kind}s)",
                )
            result = [i]
        else:
            raise self.lines.error(
                line,
                text.strip(),
                f"joint {self.kind} has {len(tokens)} components, expected {n} "
                f"(one per agent), one joint index or '*'",
            )
        self.cache[text] = result
        return result


def _preamble_entry(lines: _Lines, key: str) -> tuple[int, str, str | None]:
    """Read the next ``key: rest`` line; returns (line, rest, include/exclude)."""
    item = lines.peek()
    if item is None:
        raise lines.error(lines.last_line, None, f"file ends before '{key}:'")
    line, text = item
    match = _KEYWORD.match(text)
    if match is None or match.group(1) != key:
        token = match.group(1) if match else text.split()[0]
        raise lines.error(
            line,
            token,
            f"expected '{key}:' here (the preamble order is "
            "agents, discount, values, states, start, actions, observations)",
        )
    lines.pos += 1
    return line, match.group(3).strip(), match.group(2)


def _per_agent_lines(lines: _Lines, key: str, n_agents: int) -> list[tuple[str, ...]]:
    line, rest, _ = _preamble_entry(lines, key)
    if rest:
        raise lines.error(
            line, rest, f"'{key}:' must be followed by one line per agent"
        )
    out = []
    for agent in range(n_agents):
        number, text = lines.next(
            f"'{key}' of agent {agent} ({n_agents} lines expected)"
        )
        if _KEYWORD.match(text):
            raise lines.error(
                number,
                text.split()[0],
                f"'{key}' needs one line per agent ({n_agents}), got {agent}",
            )
        count, names = _elements(lines, number, text, f"{key} of agent {agent}")
        if count == 0 or not names:
            raise lines.error(number, text, f"agent {agent} has no {key}")
        out.append(names)
    return out


def _start(lines: _Lines, states: _Index) -> np.ndarray:
    line, rest, mode = _preamble_entry(lines, "start")
    n = len(states.names)
    if mode is not None:  # start include: / start exclude:
        if not rest:
            raise lines.error(line, "start", f"'start {mode}:' lists no states")
        chosen = sorted({i for t in rest.split() for i in states.resolve(line, t)})
        mask = np.zeros(n, dtype=bool)
        mask[chosen] = True
        if mode == "exclude":
            mask = ~mask
        if not mask.any():
            raise lines.error(line, rest, "start distribution excludes every state")
        return mask / mask.sum()
    if rest:
        tokens = rest.split()
        if len(tokens) == 1 and tokens[0] != "uniform":  # point mass on one state
            start = np.zeros(n)
            start[states.resolve(line, tokens[0])[0]] = 1.0
            return start
        number, text = line, rest
    else:
        number, text = lines.next("the start distribution")
    if text == "uniform":
        return np.full(n, 1.0 / n)
    start = _numbers(lines, number, text, n, "the start vector")
    _check_distribution(lines, number, text, start, "start distribution")
    return start


def _check_table_sizes(lines: _Lines, n_states: int, action_names, observation_names):
    """Refuse, before allocating, models whose O (JA x S x JO) or R (S x JA) is too
    big."""
    n_ja = int(np.prod([len(a) for a in action_names], dtype=object))
    n_jo = int(np.prod([len(o) for o in observation_names], dtype=object))
    item = lines.peek()
    line = item[0] if item is not None else lines.last_line
    try:
        limits.check_size(
            f"the model's tables (O: {n_ja:,} joint actions x {n_states:,} states x "
            f"{n_jo:,} joint observations, and R)",
            8.0 * n_ja * n_states * (n_jo + 1) + 24.0 * n_ja,
        )
    except limits.SizeError as err:
        raise lines.error(line, None, str(err)) from None


def _check_distribution(lines, line, token, p: np.ndarray, what: str) -> None:
    if not lines.check:
        return
    if np.any(p < -PROBABILITY_TOLERANCE) or np.any(p > 1 + PROBABILITY_TOLERANCE):
        raise lines.error(line, token, f"{what} has a probability outside [0, 1]")
    total = float(p.sum())
    if abs(total - 1.0) > PROBABILITY_TOLERANCE:
        raise lines.error(line, token, f"{what} sums to {total:.9g}, not 1")


@dataclass(frozen=True)
class DpomdpHeader:
    """A ``.dpomdp`` file's preamble: names, discount, start (no T, O or R)."""

    agent_names: tuple[str, ...]
    discount: float
    values: str
    state_names: tuple[str, ...]
    start: np.ndarray
    action_names: tuple[tuple[str, ...], ...]
    observation_names: tuple[tuple[str, ...], ...]


def _parse_header(lines: _Lines) -> DpomdpHeader:
    """The preamble, read up to the first T, O or R entry."""
    line, rest, _ = _preamble_entry(lines, "agents")
    count, agent_names = _elements(lines, line, rest, "agents")
    if not agent_names or count == 0:
        raise lines.error(line, rest or "agents", "no agents declared")
    n_agents = len(agent_names)
    line, rest, _ = _preamble_entry(lines, "discount")
    discount = _number(lines, line, rest)
    if not 0.0 < discount <= 1.0:
        raise lines.error(line, rest, "the discount must lie in (0, 1]")
    line, values, _ = _preamble_entry(lines, "values")
    if values not in ("reward", "cost"):
        raise lines.error(line, values, "values must be 'reward' or 'cost'")
    line, rest, _ = _preamble_entry(lines, "states")
    count, state_names = _elements(lines, line, rest, "states")
    if not state_names or count == 0:
        raise lines.error(line, rest or "states", "no states declared")
    states = _Index("state", state_names, lines)
    start = _start(lines, states)
    action_names = _per_agent_lines(lines, "actions", n_agents)
    observation_names = _per_agent_lines(lines, "observations", n_agents)
    _check_table_sizes(lines, len(state_names), action_names, observation_names)
    return DpomdpHeader(tuple(agent_names), discount, values, tuple(state_names), start,
                        tuple(action_names), tuple(observation_names))


def parse_dpomdp(
    text: str, source: str = "<string>", check_probabilities: bool = True
) -> TabularDecPOMDP:
    """Parse the text of a ``.dpomdp`` file; raises DpomdpError naming line and token.

    ``check_probabilities=False`` skips the sums-to-one checks of start, T and O (for
    syntax tests on example.dpomdp, which is not a valid model).
    """
    lines = _Lines(text, source)
    lines.check = check_probabilities
    header = _parse_header(lines)
    states = _Index("state", header.state_names, lines)
    action_names, observation_names = header.action_names, header.observation_names
    joint_actions = _Joint(
        "action",
        [_Index(f"action of agent {i}", n, lines) for i, n in enumerate(action_names)],
        lines,
    )
    joint_obs = _Joint(
        "observation",
        [
            _Index(f"observation of agent {i}", n, lines)
            for i, n in enumerate(observation_names)
        ],
        lines,
    )
    body = _Body(lines, states, joint_actions, joint_obs)
    body.parse()
    T, O, R = body.finish()
    return TabularDecPOMDP(
        agent_names=header.agent_names,
        state_names=header.state_names,
        action_names=action_names,
        observation_names=observation_names,
        discount=header.discount,
        start=header.start,
        T=T,
        O=O,
        R=R,
        values=header.values,
    )


class _Body:
    """The T/O/R entries: sparse transition rows, dense O and R tables."""

    def __init__(self, lines: _Lines, states: _Index, ja: _Joint, jo: _Joint):
        self.lines, self.states, self.ja, self.jo = lines, states, ja, jo
        self.n_s, self.n_ja, self.n_jo = len(states.names), ja.total, jo.total
        # T rows keyed by ja * S + s, each a dict s' -> p (files are sparse).
        self.T: dict[int, dict[int, float]] = {}
        self.T_line: dict[int, int] = {}
        self.n_T_entries = 0  # an upper bound of the entries held in self.T
        self.max_T_entries = min(
            _MAX_T_ENTRIES, limits.memory_limit() // _BYTES_PER_T_ENTRY
        )
        self.O = np.zeros((self.n_ja, self.n_s, self.n_jo))
        self.O_line = np.zeros((self.n_ja, self.n_s), dtype=np.int64)
        self.R = np.zeros((self.n_s, self.n_ja))
        self._columns: sp.csc_array | None = None  # T by next state, for R lines

    def _T_by_next_state(self) -> sp.csc_array:
        """A CSC snapshot of T as parsed so far (rows ja * S + s, columns s')."""
        if self._columns is None:
            keys = [k for k, row in self.T.items() for _ in row]
            cols = [c for row in self.T.values() for c in row]
            vals = [v for row in self.T.values() for v in row.values()]
            self._columns = sp.csc_array(
                (vals, (keys, cols)), shape=(self.n_ja * self.n_s, self.n_s)
            )
        return self._columns

    def _add_expected_reward(self, actions, froms, tos, observations, r: float) -> None:
        """R(s, a) += sum_s' T(s'|s,a) [sum_jo O(jo|a,s')] r over matched entries."""
        n = self.n_s
        csc = self._T_by_next_state()
        if len(tos) == n:
            entries = np.arange(csc.indptr[-1])
        else:
            entries = np.concatenate(
                [np.arange(csc.indptr[c], csc.indptr[c + 1]) for c in tos]
            )
        cols = np.searchsorted(csc.indptr, entries, side="right") - 1
        keys, p = csc.indices[entries], csc.data[entries]
        a, s = np.divmod(keys, n)
        wanted_a = np.zeros(self.n_ja, dtype=bool)
        wanted_a[actions] = True
        wanted_s = np.zeros(n, dtype=bool)
        wanted_s[froms] = True
        keep = wanted_a[a] & wanted_s[s]
        a, s, cols, p = a[keep], s[keep], cols[keep], p[keep]
        if observations is not None:
            p = p * self.O[a, cols][:, observations].sum(axis=1)
        added = np.bincount(s * self.n_ja + a, weights=p * r, minlength=n * self.n_ja)
        self.R += added.reshape(n, self.n_ja)

    def parse(self) -> None:
        lines = self.lines
        while (item := lines.peek()) is not None:
            lines.pos += 1
            line, text = item
            head, _, rest = text.partition(":")
            head = head.strip()
            if head not in ("T", "O", "R"):
                raise lines.error(
                    line,
                    text.split()[0],
                    "expected a T:, O: or R: entry"
                    + (
                        " (the preamble is already complete)"
                        if head in _RESERVED
                        else ""
                    ),
                )
            fields = [f.strip() for f in rest.split(":")]
            if len(fields) > 1 and fields[-1] == "":
                fields.pop()  # a trailing colon: a row or matrix follows
            getattr(self, f"_{head}")(line, fields)

    def _grow_T(self, line: int, token: str, entries: int) -> None:
        """Refuse a T entry that could take the table past its size limit."""
        self.n_T_entries += entries
        if self.n_T_entries > self.max_T_entries:
            raise self.lines.error(
                line, token,
                f"the transition table would hold up to {self.n_T_entries:,} entries, "
                f"more than the limit of {self.max_T_entries:,} "
                f"({limits.format_size(self.max_T_entries * _BYTES_PER_T_ENTRY)} "
                f"while parsing; {limits.ENV_VAR} sets it)",
            )

    # -- transitions ---------------------------------------------------------------
    def _T(self, line: int, fields: list[str]) -> None:
        lines, n = self.lines, self.n_s
        if len(fields) not in (1, 2, 4):
            raise lines.error(
                line,
                fields[-1],
                "a T entry is 'T: ja : s : s2 : p', "
                "'T: ja : s :' + row or 'T: ja :' + matrix",
            )
        actions = self.ja.resolve(line, fields[0])
        self._columns = None
        if len(fields) == 4:
            p = _number(lines, line, fields[3])
            froms = self.states.resolve(line, fields[1])
            tos = self.states.resolve(line, fields[2])
            self._grow_T(line, fields[0], len(actions) * len(froms) * len(tos))
            for a in actions:
                for s in froms:
                    key = a * n + s
                    row = self.T.setdefault(key, {})
                    for s2 in tos:
                        row[s2] = p
                    self.T_line[key] = line
            return
        if len(fields) == 2:
            froms = self.states.resolve(line, fields[1])
            number, text = lines.next("a T row")
            if text == "uniform":
                values = np.full(n, 1.0 / n)
            else:
                values = _numbers(lines, number, text, n, "a T row")
            rows = {s: values for s in froms}
        else:
            number, text = lines.next("a T matrix")
            if text == "uniform":
                rows = {s: np.full(n, 1.0 / n) for s in range(n)}
            elif text == "identity":
                rows = {s: np.eye(n)[s] for s in range(n)}
            else:
                rows = {0: _numbers(lines, number, text, n, "a T matrix row")}
                for s in range(1, n):
                    number, text = lines.next(f"a T matrix ({n} rows expected)")
                    rows[s] = _numbers(lines, number, text, n, "a T matrix row")
        self._grow_T(line, fields[0], len(actions) * len(rows) * n)
        for a in actions:
            for s, values in rows.items():
                key = a * n + s
                self.T[key] = {int(j): float(values[j]) for j in np.flatnonzero(values)}
                self.T_line[key] = line

    # -- observations --------------------------------------------------------------
    def _O(self, line: int, fields: list[str]) -> None:
        lines, n, m = self.lines, self.n_s, self.n_jo
        if len(fields) not in (1, 2, 4):
            raise lines.error(
                line,
                fields[-1],
                "an O entry is 'O: ja : s2 : jo : p', "
                "'O: ja : s2 :' + row or 'O: ja :' + matrix",
            )
        actions = self.ja.resolve(line, fields[0])
        if len(fields) == 4:
            p = _number(lines, line, fields[3])
            tos = self.states.resolve(line, fields[1])
            observations = self.jo.resolve(line, fields[2])
            index = np.ix_(actions, tos, observations)
            self.O[index] = p
            self.O_line[np.ix_(actions, tos)] = line
            return
        if len(fields) == 2:
            tos = self.states.resolve(line, fields[1])
            number, text = lines.next("an O row")
            if text == "uniform":
                values = np.full((1, m), 1.0 / m)
            elif text == "identity":
                raise lines.error(number, text, "identity is not allowed for O")
            else:
                values = _numbers(lines, number, text, m, "an O row")[None, :]
        else:
            tos = list(range(n))
            number, text = lines.next("an O matrix")
            if text == "uniform":
                values = np.full((1, m), 1.0 / m)
            elif text == "identity":
                raise lines.error(number, text, "identity is not allowed for O")
            else:
                rows = [_numbers(lines, number, text, m, "an O matrix row")]
                for _ in range(1, n):
                    number, text = lines.next(f"an O matrix ({n} rows expected)")
                    rows.append(_numbers(lines, number, text, m, "an O matrix row"))
                values = np.array(rows)
        self.O[np.ix_(actions, tos)] = values[None, :, :]
        self.O_line[np.ix_(actions, tos)] = line

    # -- rewards -------------------------------------------------------------------
    def _R(self, line: int, fields: list[str]) -> None:
        lines, n, m = self.lines, self.n_s, self.n_jo
        if len(fields) not in (2, 3, 5):
            raise lines.error(
                line,
                fields[-1],
                "an R entry is 'R: ja : s : s2 : jo : r', "
                "'R: ja : s : s2 :' + row or 'R: ja : s :' + matrix",
            )
        actions = self.ja.resolve(line, fields[0])
        froms = self.states.resolve(line, fields[1])
        if len(fields) == 5:
            r = _number(lines, line, fields[4])
            if fields[2] == "*" and fields[3] == "*":  # R(s, ja) itself: assign
                self.R[np.ix_(froms, actions)] = r
                return
            tos = self.states.resolve(line, fields[2])
            observations = (
                None if fields[3] == "*" else self.jo.resolve(line, fields[3])
            )
            self._add_expected_reward(actions, froms, tos, observations, r)
            return
        if len(fields) == 3:
            tos = self.states.resolve(line, fields[2])
            number, text = lines.next("an R row")
            rewards = {s2: _numbers(lines, number, text, m, "an R row") for s2 in tos}
        else:
            number, text = lines.next("an R matrix")
            rewards = {0: _numbers(lines, number, text, m, "an R matrix row")}
            for s2 in range(1, n):
                number, text = lines.next(f"an R matrix ({n} rows expected)")
                rewards[s2] = _numbers(lines, number, text, m, "an R matrix row")
        for a in actions:
            for s in froms:
                row = self.T.get(a * n + s, {})
                for s2, r in rewards.items():
                    p = row.get(s2, 0.0)
                    if p:
                        self.R[s, a] += p * float(self.O[a, s2] @ r)

    # -- checks --------------------------------------------------------------------
    def finish(self) -> tuple[sp.csr_array, np.ndarray, np.ndarray]:
        lines, n = self.lines, self.n_s
        rows, cols, data = [], [], []
        for key in range(self.n_ja * n):
            row = self.T.get(key)
            a, s = divmod(key, n)
            if row is None and not lines.check:
                continue
            if row is None:
                raise lines.error(
                    None,
                    None,
                    f"T(. | s={self.states.names[s]}, ja={a}) is never given "
                    "(every transition row must sum to 1)",
                )
            values = np.fromiter(row.values(), dtype=np.float64, count=len(row))
            _check_distribution(
                lines,
                self.T_line[key],
                f"T row ja={a} s={self.states.names[s]}",
                values,
                "transition row",
            )
            rows.extend([key] * len(row))
            cols.extend(row.keys())
            data.append(values)
        values = np.concatenate(data) if data else np.zeros(0)
        keep = values != 0.0
        T = sp.csr_array(
            (values[keep], (np.array(rows)[keep], np.array(cols)[keep])),
            shape=(self.n_ja * n, n),
        )
        sums = self.O.sum(axis=-1)
        bad = (
            np.zeros((0, 2))
            if not lines.check
            else np.argwhere(
                (np.abs(sums - 1.0) > PROBABILITY_TOLERANCE)
                | (self.O < -PROBABILITY_TOLERANCE).any(axis=-1)
                | (self.O > 1 + PROBABILITY_TOLERANCE).any(axis=-1)
            )
        )
        if bad.size:
            a, s2 = (int(v) for v in bad[0])
            line = int(self.O_line[a, s2]) or None
            raise lines.error(
                line,
                f"O row ja={a} s'={self.states.names[s2]}",
                f"observation row sums to {sums[a, s2]:.9g} (must be 1, each "
                "probability in [0, 1])" + ("" if line else " (never given)"),
            )
        if not np.isfinite(self.R).all():
            a_s = np.argwhere(~np.isfinite(self.R))[0]
            raise lines.error(
                None, None, f"R(s={self.states.names[a_s[0]]}, ja={a_s[1]}) overflows "
                "the float range (rewards too large)"
            )
        return T, self.O, self.R


def decode_text(data: bytes, source: str) -> str:
    """UTF-8 text of a file; a byte that is not UTF-8 is a DpomdpError naming its
    line."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        bad = data[err.start : err.end]
        raise DpomdpError(
            source, line, None, f"not UTF-8 text (byte {bad!r} at offset {err.start})"
        ) from None


def read_header(path: str | Path) -> DpomdpHeader:
    """A ``.dpomdp`` file's preamble only (sizes, discount), without its tables:
    what ``decpomdp-pso-report benchmarks`` lists, at a fraction of a full load."""
    path = Path(path)
    lines = _Lines(decode_text(path.read_bytes(), str(path)), str(path))
    return _parse_header(lines)


def load_dpomdp(path: str | Path) -> TabularDecPOMDP:
    """Load a ``.dpomdp`` file; raises FileNotFoundError or DpomdpError."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no .dpomdp file at {path} (resolved {path.resolve()})"
        )
    return parse_dpomdp(decode_text(path.read_bytes(), str(path)), source=str(path))
