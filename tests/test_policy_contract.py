"""The declared capabilities of policies, problems and optimizers, and their pairing."""

from __future__ import annotations

import pytest

from pso_decpomdp import registry
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.policies.base import FORMS, TABLES, WEIGHTS
from pso_decpomdp.policies.fsc import FSCPolicy
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.base import policy_form
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.problems.tiger import PaperTiger


def targets(group):
    return [e.load() for e in registry.entries(group).values()]


@pytest.mark.parametrize("cls", targets("policy"), ids=lambda c: c.__name__)
def test_every_policy_declares_its_forms_and_kind(cls):
    assert cls.forms and set(cls.forms) <= set(FORMS)
    assert cls.params_kind in (WEIGHTS, TABLES)
    assert callable(cls.for_problem)


@pytest.mark.parametrize("cls", targets("problem"), ids=lambda c: c.__name__)
def test_every_problem_declares_the_forms_it_reads(cls):
    assert cls.policy_forms and set(cls.policy_forms) <= set(FORMS)
    assert callable(cls.check_form)


@pytest.mark.parametrize("cls", targets("optimizer"), ids=lambda c: c.__name__)
def test_every_optimizer_searches_a_declared_kind(cls):
    assert issubclass(cls, Optimizer)
    assert cls.searches in (WEIGHTS, TABLES)
    assert "needs_tables" not in dir(cls)  # the legacy flag is gone: searches says it


def test_searches_defaults_to_weights_in_the_contract():
    class Declared(Optimizer):
        searches = TABLES

    class Plain(Optimizer):
        pass

    assert [c.searches for c in (Declared, Plain)] == [TABLES, WEIGHTS]


@pytest.mark.parametrize(
    "problem, policy, form",
    [
        (DecTiger(horizon=2), MLPPolicy, "action_tables"),  # the problem's first choice
        (DecTiger(horizon=2), FSCPolicy, "controllers"),
        (DecTiger(horizon=2), TabularPolicy, "action_tables"),
        (PaperTiger(), TabularPolicy, "action_tables"),
        (Navigation(), MLPPolicy, "headings"),
    ],
)
def test_policy_form_is_the_first_form_both_sides_share(problem, policy, form):
    assert policy_form(problem, policy) == form


@pytest.mark.parametrize(
    "problem, policy",
    [
        (Navigation(), FSCPolicy),
        (Navigation(), TabularPolicy),
        (PaperTiger(), FSCPolicy),
    ],
)
def test_no_shared_form_is_refused_saying_what_each_side_needs(problem, policy):
    with pytest.raises(ValueError, match=f"{policy.__name__} needs .* offers"):
        policy_form(problem, policy)
