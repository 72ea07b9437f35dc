"""Property-based fuzzing (Hypothesis) of the .dpomdp parser and of config validation.

Random mutations of the bundled files give a valid model or one DpomdpError that
names the file (and the line and token where there is one), quickly; random
overrides give a runnable config or one config error, never another exception.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from hydra.errors import HydraException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf.errors import OmegaConfBaseException

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import DpomdpError, decode_text, parse_dpomdp
from pso_decpomdp.experiment import cli
from pso_decpomdp.experiment.entry import one_line as _one_line
from pso_decpomdp.rundir import limits

SMALL = ("dectiger", "dectiger_skewed", "broadcastChannel", "recycling", "2generals",
         "prisoners", "relay4", "GridSmall")
TEXTS = {name: benchmarks.instance_path(name).read_bytes() for name in SMALL}
TOKENS = ["nan", "NaN", "inf", "-inf", "1e400", "-1", "0", "1.5", "0.5", "²", "٣",
          "*", ":", "uniform", "identity", "99999999999", "1000000", "x" * 2000,
          "T:", "O:", "R:", "start:", "states:", "agents:", "#", "\t", "-", "1e-400"]
SECONDS = 5.0  # every parse, valid or not, ends well within this


@contextmanager
def memory_limit(size: str):
    old = os.environ.get(limits.ENV_VAR)
    os.environ[limits.ENV_VAR] = size
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(limits.ENV_VAR)
        else:
            os.environ[limits.ENV_VAR] = old


@st.composite
def mutated_files(draw):
    """(name, bytes): a bundled file with a few token, line or byte mutations."""
    name = draw(st.sampled_from(SMALL))
    lines = TEXTS[name].split(b"\n")
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["token", "token", "delete", "duplicate", "bytes",
                                     "truncate"]))
        words = lines[i].split(b" ")
        if kind == "token":
            j = draw(st.integers(0, len(words) - 1))
            new = draw(st.sampled_from(TOKENS) | st.text(max_size=8))
            words[j] = new.encode("utf-8", "surrogatepass")
            lines[i] = b" ".join(words)
        elif kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "bytes":
            lines[i] = lines[i] + draw(st.binary(min_size=1, max_size=4))
        else:
            lines = lines[: i + 1]
        if not lines:
            lines = [b""]
    return name, b"\n".join(lines)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_files())
def test_mutated_files_parse_or_fail_with_one_clear_error(case):
    name, data = case
    source = f"{name}-mutant.dpomdp"
    start = time.perf_counter()
    with memory_limit("200MB"):
        try:
            model = parse_dpomdp(decode_text(data, source), source=source)
        except DpomdpError as err:
            message = str(err)
            assert message.startswith(source)
            assert "\n" not in message and len(message) < 1000
            if err.line is not None:
                assert f"{source}, line {err.line}:" in message
                assert 1 <= err.line <= data.count(b"\n") + 1
        else:
            assert np.isfinite(model.R).all() and np.isfinite(model.O).all()
            np.testing.assert_allclose(model.start.sum(), 1.0, atol=1e-6)
    assert time.perf_counter() - start < SECONDS


KEYS = {
    "trials": st.integers(-3, 10**13),
    "iterations": st.integers(-3, 10**9),
    "n_particles": st.integers(-3, 10**12),
    "seed": st.integers(-10, 2**70),
    "n_jobs": st.integers(-5000, 5000),
    "trial_offset": st.integers(-3, 10**6),
    "optimizer.w": st.floats(allow_nan=True, allow_infinity=True),
    "optimizer.c1": st.floats(allow_nan=True, allow_infinity=True),
    "optimizer.init_velocity": st.floats(allow_nan=True, allow_infinity=True),
    "optimizer.init_position": st.floats(allow_nan=True, allow_infinity=True),
    "optimizer.ring_radius": st.integers(-3, 10**6),
    "optimizer.topology": st.sampled_from(["global", "ring", "star", ""]),
    "optimizer.velocity_clamp": st.none() | st.floats(allow_nan=True),
    "policy.hidden": st.integers(-3, 10**7),
    "policy.activation": st.sampled_from(["tanh", "relu", "sigmoid", "softmax"]),
    "record_iterations": st.lists(st.integers(-2, 100), max_size=3),
}


def _value(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, list):
        return "[" + ",".join(map(str, value)) + "]"
    return str(value)


@pytest.fixture(scope="module")
def hydra_config():
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        yield


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    st.dictionaries(st.sampled_from(sorted(KEYS)), st.none(), max_size=4).flatmap(
        lambda keys: st.fixed_dictionaries({k: KEYS[k] for k in keys})
    )
)
def test_random_overrides_give_a_config_or_one_config_error(hydra_config, overrides):
    args = [f"{k}={_value(v)}" for k, v in overrides.items()]
    try:
        cfg = compose("config", overrides=args)
        cli.make_setup(cfg)
    except cli.ConfigError as err:
        assert "\n" not in str(err)
    except (HydraException, OmegaConfBaseException) as err:
        assert "\n" not in _one_line(err)
