"""The contract every problem passes (problems/base.py), for every configured pairing.

Cases come from conf/problem/*.yaml and conf/policy/*.yaml: each problem as its YAML
builds it, with every policy whose form it reads. A new problem joins by its module
and its YAML: shapes, determinism with the same stream, batch consistency (a batch's
fitness is its rows' fitness), agreement with its plain-loop reference and refusal
of forms it does not read are then checked for it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hydra.utils import get_class, instantiate
from omegaconf import OmegaConf

from pso_decpomdp.optimizers.base import random_tables
from pso_decpomdp.policies.base import FORMS, TABLES, Policy
from pso_decpomdp.problems.base import Problem, policy_form

CONF = Path(__file__).resolve().parents[1] / "conf"
# Options a YAML cannot default: problem=dpomdp needs a model, the smallest one.
REQUIRED = {"dpomdp": {"instance": "dectiger"}}
ROWS = 6


def node(group: str, option: str) -> dict:
    text = yaml.safe_load((CONF / group / f"{option}.yaml").read_text())
    text.pop("defaults", None)
    # a value that follows the optimizer (${oc.select:...}) takes its default here
    return OmegaConf.to_container(OmegaConf.create(text), resolve=True)


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def build_problem(option: str) -> Problem:
    return instantiate({**node("problem", option), **REQUIRED.get(option, {})},
                       _convert_="all")


def pairings() -> list[tuple[str, str]]:
    out = []
    for problem in options("problem"):
        cls = get_class(node("problem", problem)["_target_"])
        for policy in options("policy"):
            policy_cls = get_class(node("policy", policy)["_target_"])
            if set(cls.policy_forms) & set(policy_cls.forms):
                out.append((problem, policy))
    return out


PAIRS = pairings()
IDS = [f"{p}-{q}" for p, q in PAIRS]
_built: dict = {}


def built(pair: tuple[str, str]):
    """(problem, policy) of a pairing, built once per session (models load once)."""
    if pair not in _built:
        problem = build_problem(pair[0])
        options = node("policy", pair[1])
        cls = get_class(options.pop("_target_"))
        _built[pair] = problem, cls.for_problem(problem, **options)
    return _built[pair]


def draw(policy, rows: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if policy.params_kind == TABLES:
        return np.stack([random_tables(policy.table_shapes, rng) for _ in range(rows)])
    return rng.normal(0.0, 1.0, (rows, policy.n_params))


def test_every_problem_yaml_has_a_pairing():
    assert {p for p, _ in PAIRS} == set(options("problem"))


@pytest.mark.parametrize("pair", PAIRS, ids=IDS)
def test_builds_as_a_problem_and_checks_its_form(pair):
    problem, policy = built(pair)
    assert isinstance(problem, Problem) and isinstance(policy, Policy)
    problem.check_form(policy_form(problem, policy))


@pytest.mark.parametrize("pair", PAIRS, ids=IDS)
def test_shapes(pair):
    problem, policy = built(pair)
    fitness = problem.evaluate(policy, draw(policy, ROWS), np.random.default_rng(0))
    assert fitness.shape == (ROWS,) and fitness.dtype == np.float64
    assert np.isfinite(fitness).all()
    if problem.known_optimum is not None:  # above a proven optimum is an evaluator bug
        assert (fitness <= problem.known_optimum + 1e-9).all()


@pytest.mark.parametrize("pair", PAIRS, ids=IDS)
def test_same_stream_same_fitness(pair):
    problem, policy = built(pair)
    params = draw(policy, ROWS)
    first = problem.evaluate(policy, params, np.random.default_rng(7))
    again = problem.evaluate(policy, params, np.random.default_rng(7))
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize("pair", PAIRS, ids=IDS)
def test_a_batch_scores_as_its_rows(pair):
    problem, policy = built(pair)
    params = draw(policy, ROWS, seed=1)
    batch = problem.evaluate(policy, params, np.random.default_rng(3))
    rows = [problem.evaluate(policy, params[i : i + 1], np.random.default_rng(3))[0]
            for i in range(ROWS)]
    np.testing.assert_allclose(batch, rows, rtol=0, atol=1e-9)


@pytest.mark.parametrize("pair", PAIRS, ids=IDS)
def test_the_loop_reference_agrees(pair):
    problem, policy = built(pair)
    params = draw(policy, 3, seed=2)
    fast = problem.evaluate(policy, params, np.random.default_rng(4))
    loops = problem.evaluate_reference(policy, params, np.random.default_rng(4))
    np.testing.assert_allclose(fast, loops, rtol=0, atol=1e-9)


@pytest.mark.parametrize("option", options("problem"))
def test_forms_it_does_not_read_are_refused(option):
    problem = build_problem(option)
    for form in set(FORMS) - set(problem.policy_forms):
        other = type("Other", (Policy,), {"forms": (form,)})
        with pytest.raises(ValueError, match="Other needs"):
            policy_form(problem, other)
