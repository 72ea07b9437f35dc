"""The first screens a new user meets: ``--help``, and the refusal of a typo."""

import pytest
from conftest import run_cli
from hydra import compose, initialize_config_module

from pso_decpomdp import registry
from pso_decpomdp.experiment import cli, suggest
from pso_decpomdp.report import cli as report_cli


def test_help_lists_every_registered_option_and_no_internal_group(tmp_path):
    done = run_cli("--help", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert text.startswith("decpomdp-pso: search one policy per agent")
    for group in registry.GROUPS:
        assert f"({group}=NAME):" in text
        for name, entry in registry.entries(group).items():
            assert f"  {name}  " in text and entry.summary in text, name
    for internal in ("_schema", "powered by Hydra", "settings:", "tuned", "budget:",
                     "leaderboard:", "== Config"):
        assert internal not in text, internal
    assert "outputs/<date>/<time>_<id>/" in text  # where results go
    examples = [line.split()[1:] for line in text.splitlines()
                if line.startswith("  decpomdp-pso ")]
    assert len(examples) == 3
    for words in examples:  # each builds (a sweep: its first values)
        overrides = [w.split(",")[0] for w in words if w != "-m"]
        with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
            cli.build(compose("config", overrides=overrides))


def test_every_option_yaml_opens_with_a_one_line_summary():
    for group in registry.GROUPS:
        for name, entry in registry.entries(group).items():
            summary = entry.summary
            assert summary.endswith(".") and 20 <= len(summary) <= 86, (name, summary)
            assert "docs/" not in summary and "(" not in summary[-2:], summary


def test_the_report_command_names_itself():
    text = report_cli.parser().format_help()
    assert text.startswith("usage: decpomdp-pso-report")


@pytest.mark.parametrize(
    "override, line",
    [
        ("optimizer=psoo", ("optimizer=psoo is not an option (did you mean pso?); "
         "optimizer is one of: bounded_dp, brute_force, cmaes, de, dice, dp_jesp, "
         "es, fsc_ascent, jesp, memetic, pso, random, sep_cmaes")),
        ("problem=tigre", "problem=tigre is not an option (did you mean tiger?)"),
        ("optimizr.w=0.5", ("optimizr is not a config key (did you mean optimizer?); "
         "top-level keys: problem, policy, optimizer, trials,")),
        ("optimizer.ww=0.5", ("optimizer.ww is not a config key (did you mean "
         "optimizer.w?); keys of optimizer: w, c1, c2, topology,")),
        ("+optimizr.w=0.5", "optimizr is not a config key (did you mean optimizer?)"),
        ("policy.hiden=3", ("policy.hiden is not a config key (did you mean "
         "policy.hidden?); keys of policy: hidden, activation, shared")),
    ],
)
def test_an_unknown_choice_or_key_gets_one_line_with_the_valid_ones(
        tmp_path, override, line):
    done = run_cli(override, cwd=tmp_path)
    assert done.returncode == 2
    (printed,) = done.stderr.strip().splitlines()
    assert printed.startswith(f"decpomdp-pso: error: {line}"), printed
    assert "_schema" not in printed


def test_a_choice_nothing_resembles_gets_the_list_without_a_guess():
    message = ("In 'config': Could not find 'budget/zzz'\n\nAvailable options in "
               "'budget':\n\tdectiger\n\ttiger\n\ttiger_schema\nConfig search path:")
    assert suggest.unknown_choice(message) == (
        "budget=zzz is not an option; budget is one of: dectiger, tiger")
    assert suggest.unknown_choice("some other error") is None
    assert suggest.key_line("", "zzz", ["hydra", "trials"]) == (
        "zzz is not a config key; top-level keys: trials")
