"""Planners: model-based searchers, built with the finite Dec-POMDP model.

An optimizer never sees the problem; a planner is an optimizer that also receives the
model. It inherits ``planners.base.Planner`` (``needs_model = True``) and the command
passes ``model``
(``TabularDecPOMDP``), ``horizon`` and ``discount`` to its constructor. Otherwise it
is an ordinary ask/tell optimizer: it proposes joint policies, the runner evaluates
them (same budget, CSVs, seeding and resume as every other searcher), and the
planner's own exact computations only decide what to propose next.
"""
