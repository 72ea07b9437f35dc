"""The .dpomdp loader: benchmarks load, example syntax, errors name line and token."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import DpomdpError, load_dpomdp, parse_dpomdp

BENCHMARKS = benchmarks.directory()

# file: (|S|, |A_i|, |Omega_i|, discount in file), from SOURCES.md
EXPECTED = {
    "dectiger": (2, (3, 3), (2, 2), 1.0),
    "dectiger_skewed": (2, (3, 3), (2, 2), 1.0),
    "broadcastChannel": (4, (2, 2), (2, 2), 1.0),
    "GridSmall": (16, (5, 5), (2, 2), 0.9),
    "recycling": (4, (3, 3), (2, 2), 0.9),
    "boxPushingUAI07": (100, (4, 4), (5, 5), 1.0),
    "Grid3x3corners": (81, (5, 5), (9, 9), 1.0),
    "fireFighting_2_3_3": (432, (3, 3), (2, 2), 1.0),
    "fireFighting_2_4_3": (2025, (4, 4), (2, 2), 1.0),
    "Mars": (256, (6, 6), (8, 8), 1.0),
    "oneDoor_2_7_0.20_0.00_0_2": (65, (4, 4), (2, 2), 0.95),
    "relay4": (4, (3, 3), (3, 3), 0.95),
    "2generals": (2, (2, 2), (2, 2), 1.0),
    "prisoners": (1, (2, 2), (2, 2), 1.0),
}


def dectiger_text() -> str:
    return (BENCHMARKS / "dectiger.dpomdp").read_text()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_benchmark_loads_with_its_declared_sizes(name):
    start = time.perf_counter()
    model = load_dpomdp(BENCHMARKS / f"{name}.dpomdp")
    assert (
        time.perf_counter() - start < 30.0
    )  # "within seconds"; about 1 s for the largest
    n_states, n_actions, n_obs, discount = EXPECTED[name]
    assert model.n_states == n_states
    assert model.n_actions == n_actions and model.n_observations == n_obs
    assert model.discount == pytest.approx(discount)
    assert model.start.shape == (n_states,) and model.start.sum() == pytest.approx(1.0)
    row_sums = np.asarray(model.T.sum(axis=1)).ravel()
    np.testing.assert_allclose(row_sums, 1.0, atol=1e-9)
    np.testing.assert_allclose(model.O.sum(axis=-1), 1.0, atol=1e-9)
    assert model.R.shape == (n_states, model.n_joint_actions)


def test_firefighting_start_include_is_uniform_over_named_states():
    model = load_dpomdp(BENCHMARKS / "fireFighting_2_4_3.dpomdp")
    support = np.flatnonzero(model.start)
    assert len(support) == 81
    np.testing.assert_allclose(model.start[support], 1 / 81)
    assert all(model.state_names[s].endswith("start_start") for s in support)


def test_reward_on_next_state_is_its_expectation_gridsmall():
    # R: * : * : 0 : * : 1.0 (and 5, 10, 15): R(s, a) = P(arrive in a meeting state).
    model = load_dpomdp(BENCHMARKS / "GridSmall.dpomdp")
    meeting = [0, 5, 10, 15]
    expected = model.dense_T()[:, :, meeting].sum(axis=-1).T
    np.testing.assert_allclose(model.R, expected, atol=1e-12)


def test_broadcast_point_mass_start_and_wildcard_override():
    model = load_dpomdp(BENCHMARKS / "broadcastChannel.dpomdp")
    assert model.start.tolist() == [0, 0, 0, 1]


def test_example_file_is_rejected_naming_the_out_of_range_line():
    with pytest.raises(DpomdpError) as info:
        load_dpomdp(BENCHMARKS / "example.dpomdp")
    assert "line 199" in str(info.value) and info.value.token == "2"
    assert "out of range" in str(info.value)


def test_example_syntax_parses_every_form():
    # Give agent 1 three actions and keep R's state in range; then every construct of
    # the documentation file parses (its rows do not sum to 1, so checks are off).
    text = (BENCHMARKS / "example.dpomdp").read_text()
    text = text.replace("a13\n2\n", "a13\n3\n").replace(
        "R: * : 1 : 3 :", "R: * : 1 : 1 :"
    )
    model = parse_dpomdp(text, check_probabilities=False)
    T = model.dense_T()
    assert model.start.tolist() == [1.0, 0.0]  # start exclude: s2
    np.testing.assert_allclose(
        T[0], [[0.11111, 0.88888], [0.5, 0.5]]
    )  # T: 0 0 : 0 : row
    np.testing.assert_allclose(T[1, 0], [0.123, 0.876])  # one joint index: T: 1 : 0 :
    np.testing.assert_allclose(T[2], np.eye(2))  # T: 2 : identity
    np.testing.assert_allclose(T[3], [[0.2222, 0.2233], [0.2244, 0.2255]])  # matrix
    np.testing.assert_allclose(T[4, 0], [0.66666, 0.33333])  # scalar overrides
    np.testing.assert_allclose(T[5], 0.5)  # T: * * : * : * : 0.5 overwrote the matrix
    np.testing.assert_allclose(
        model.O[5], [[0.1, 0.8, 0.05, 0.05], [0.6, 0.3, 0.06, 0.04]]
    )
    assert model.R[0, 3] == -100 and model.R[1, 3] == -2  # set, then set again


def _write(tmp_path, text: str) -> Path:
    path = tmp_path / "bad.dpomdp"
    path.write_text(text)
    return path


def _line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


def test_probabilities_that_do_not_sum_to_one_name_the_line(tmp_path):
    extra = "T: listen listen : tiger-left : tiger-right : 0.3"
    text = dectiger_text().replace("identity \n", "identity \n" + extra + "\n")
    with pytest.raises(DpomdpError, match="sums to 1.3") as info:
        load_dpomdp(_write(tmp_path, text))
    assert f"line {_line_of(text, extra)}" in str(info.value)


def test_observation_row_bad_sum_names_the_line(tmp_path):
    bad = "O: listen listen : tiger-right : hear-left hear-left : 0.0225"
    text = dectiger_text().replace(bad, bad.replace("0.0225", "0.5"))
    with pytest.raises(DpomdpError, match="observation row sums to") as info:
        load_dpomdp(_write(tmp_path, text))
    assert f"line {_line_of(text, bad.replace('0.0225', '0.5'))}" in str(info.value)


def test_unknown_name_is_named(tmp_path):
    text = dectiger_text().replace("R: listen listen:", "R: listen listne:")
    with pytest.raises(
        DpomdpError, match="no action of agent 1 is named .listne."
    ) as info:
        load_dpomdp(_write(tmp_path, text))
    assert info.value.token == "listne"
    assert f"line {_line_of(text, 'listne')}" in str(info.value)


def test_wrong_count_of_numbers_is_named(tmp_path):
    text = dectiger_text().replace("start: \nuniform", "start: \n0.5 0.3 0.2")
    with pytest.raises(DpomdpError, match="needs 2 numbers, got 3") as info:
        load_dpomdp(_write(tmp_path, text))
    assert f"line {_line_of(text, '0.5 0.3 0.2')}" in str(info.value)


def test_wrong_count_of_joint_components_is_named(tmp_path):
    text = dectiger_text().replace("T: listen listen :", "T: listen listen listen :")
    with pytest.raises(DpomdpError, match="has 3 components, expected 2") as info:
        load_dpomdp(_write(tmp_path, text))
    assert info.value.token == "listen listen listen"


def test_truncated_file_is_named(tmp_path):
    text = dectiger_text()
    cut = text[: text.index("T: listen listen :")] + "T: listen listen :\n"
    with pytest.raises(DpomdpError, match="file ends while reading a T matrix") as info:
        load_dpomdp(_write(tmp_path, cut))
    assert info.value.line == len(cut.splitlines())
    preamble = text[: text.index("observations:")]
    with pytest.raises(DpomdpError, match="file ends before 'observations:'"):
        load_dpomdp(_write(tmp_path, preamble))


def test_preamble_out_of_order_is_named(tmp_path):
    text = dectiger_text().replace("values: reward\n", "")
    with pytest.raises(DpomdpError, match="expected 'values:'") as info:
        load_dpomdp(_write(tmp_path, text))
    assert info.value.token == "states"


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no .dpomdp file"):
        load_dpomdp(tmp_path / "missing.dpomdp")


# -- issue 14: non-finite and invalid models, encodings, long tokens ----------------
LISTEN = "O: listen listen : tiger-left : hear-left hear-left : 0.7225"
T_LL = "T: listen listen : tiger-left : "
BAD_MODELS = {
    "nan in T": (
        "T: * :\nuniform",
        f"T: * :\nuniform\n{T_LL}tiger-left : nan",
        "expected a number",
        "nan",
    ),
    "overflow in T": (
        "T: * :\nuniform",
        f"T: * :\nuniform\n{T_LL}tiger-left : 1e400",
        "out of float range",
        "1e400",
    ),
    "nan in O": (LISTEN, LISTEN.replace("0.7225", "NaN"), "expected a number", "NaN"),
    "inf in R": (
        "R: listen listen: * : * : * : -2",
        "R: listen listen: * : * : * : inf",
        "expected a number",
        "inf",
    ),
    "overflow in R": (
        "R: listen listen: * : * : * : -2",
        "R: listen listen: * : * : * : -1e999",
        "out of float range",
        "-1e999",
    ),
    "nan in start": (
        "start: \nuniform",
        "start: \n0.5 nan",
        "expected a number",
        "nan",
    ),
    "T above 1": (
        "identity \n",
        f"identity \n{T_LL}tiger-left : 1.5\n{T_LL}tiger-right : -0.5\n",
        "probability outside [0, 1]",
        None,
    ),
    "start above 1": (
        "start: \nuniform",
        "start: \n1.5 -0.5",
        "probability outside [0, 1]",
        "1.5 -0.5",
    ),
    "discount 0": ("discount: 1 ", "discount: 0", "discount must lie in (0, 1]", "0"),
    "discount above 1": (
        "discount: 1 ",
        "discount: 1.5",
        "discount must lie in (0, 1]",
        "1.5",
    ),
    "duplicate state": (
        "states: tiger-left tiger-right",
        "states: tiger-left tiger-left",
        "declared twice",
        "tiger-left",
    ),
    "duplicate action": (
        "listen open-left open-right\nlisten",
        "listen listen open-right\nlisten",
        "declared twice",
        "listen",
    ),
    "superscript digit": (
        "agents: 2 ",
        "agents: ²",
        "expected 'observations:'",
        "listen",
    ),
    "non-ASCII digits in a number": (
        LISTEN,
        LISTEN.replace("0.7225", "٠.٧٢٢٥"),
        "expected a number",
        "٠.٧٢٢٥",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_MODELS))
def test_invalid_models_are_refused_naming_file_line_and_token(tmp_path, case):
    old, new, message, token = BAD_MODELS[case]
    text = dectiger_text()
    assert old in text
    text = text.replace(old, new, 1)
    path = _write(tmp_path, text)
    with pytest.raises(DpomdpError, match=re.escape(message)) as info:
        load_dpomdp(path)
    assert str(info.value).startswith(f"{path}, line ")
    if token is not None:
        assert info.value.token == token


def test_a_superscript_digit_is_a_name_not_a_count():
    # '²'.isdigit() is True but int('²') fails: counts are ASCII digits only, so
    # 'states: ²' declares one state named '²'.
    text = dectiger_text().replace("states: tiger-left tiger-right", "states: ²")
    with pytest.raises(DpomdpError, match="no state is named 'tiger-left'"):
        parse_dpomdp(text, source="x")


def test_bytes_that_are_not_utf8_name_their_line(tmp_path):
    data = dectiger_text().encode()
    at = data.index(b"listen open-left")
    path = tmp_path / "latin1.dpomdp"
    path.write_bytes(data[:at] + b"\xe9" + data[at:])
    with pytest.raises(DpomdpError, match=r"not UTF-8 text \(byte b'\\xe9'") as info:
        load_dpomdp(path)
    assert info.value.line == data[:at].count(b"\n") + 1
    assert str(info.value).startswith(f"{path}, line ")


def test_a_megabyte_token_is_not_echoed_whole():
    text = dectiger_text().replace("listen listen :\nidentity", "x" * 1_000_000 + " :\n"
                                   "identity")
    with pytest.raises(DpomdpError) as info:
        parse_dpomdp(text, source="long.dpomdp")
    assert len(str(info.value)) < 500 and "1,000,000 characters" in str(info.value)


def test_code_built_models_are_checked_too():
    from dataclasses import replace

    from pso_decpomdp.problems.dec_tiger import dec_tiger_model

    model = dec_tiger_model()
    R = model.R.copy()
    R[0, 0] = np.nan
    with pytest.raises(ValueError, match="R holds NaN or infinite values"):
        replace(model, R=R)
    with pytest.raises(ValueError, match="discount must lie in"):
        replace(model, discount=0.0)
