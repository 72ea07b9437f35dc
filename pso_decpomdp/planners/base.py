"""The planner contract: an optimizer that plans with the finite model.

A planner is an ``Optimizer`` (ask/tell, budget in evaluated policies) that declares
``needs_model``: the command passes it ``model`` (``TabularDecPOMDP``), ``horizon``
and ``discount`` as constructor arguments, and refuses problems without a model.
Like every optimizer it may also declare ``takes_policy`` to receive the run's policy
object (``policy``: a controller's nodes, a table's shapes) instead of re-deriving it
from ``n_params``; the search space itself is ``policy.search_space``. One function
builds every run (``experiment/setup.py``), so these are the only ways in.
"""

from __future__ import annotations

from typing import ClassVar

from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.policies.base import TABLES, ParamKind


class Planner(Optimizer):
    """An optimizer over action tables that reads the finite model."""

    searches: ClassVar[ParamKind] = TABLES
    needs_model: ClassVar[bool] = True
