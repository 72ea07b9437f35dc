# @package _global_
# DP-JESP: its unit of work is one best response (a dynamic program), so the plain
# command's budget is 1,000 of them (the issue-18 measurement: the optimum on 32 of
# the 33 cells up to h = 5) rather than the 10,000 policies of budget/dpomdp.yaml.
evaluations: 1000
