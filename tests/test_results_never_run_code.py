"""Reading a results directory never runs code: a crafted config snapshot (a nested
``_target_`` anywhere, any module name in ``problem.env`` or a ``_target_``) makes
no reader import, call or construct what it names (docs/robustness.md)."""

from __future__ import annotations

import copy
import importlib.util
import re
import shutil
import sys
from pathlib import Path

import pytest
import yaml
from test_leaderboard_report import write_study

pytest.importorskip("mpe2")

from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

from pso_decpomdp import api
from pso_decpomdp.experiment.cli import run
from pso_decpomdp.report import cli as report_cli

REPO = Path(__file__).resolve().parents[1]
READER_DIRS = ("pso_decpomdp/report", "pso_decpomdp/rundir", "pso_decpomdp/leaderboard",
               "scripts")
EVIL = "evil_zoo_module"  # written into tmp; importing it writes a marker file
EVIL_SOURCE = """
from pathlib import Path
Path(__file__).with_name("IMPORTED").write_text("imported")
def parallel_env(**kwargs):
    Path(__file__).with_name("CALLED").write_text("called")
class EvilProblem:
    def __init__(self, *args, **kwargs):
        Path(__file__).with_name("CALLED").write_text("called")
EvilPolicy = EvilProblem
"""


def _calls(victim: Path, marker: Path) -> dict:
    open_victim = {"_target_": "builtins.open", "_args_": [str(victim), "w"]}
    touch = {"_target_": "pathlib.Path.touch", "_args_": [str(marker)]}
    return {"open": open_victim, "touch": touch}


def crafted(config: dict, case: str, victim: Path, marker: Path) -> dict:
    """The run's own snapshot with one hostile change."""
    calls = _calls(victim, marker)
    cfg = copy.deepcopy(config)
    problem, policy, optimizer = cfg["problem"], cfg["policy"], cfg["optimizer"]
    if case == "env_kwargs open":
        problem["env_kwargs"] = {"x": calls["open"]}
    elif case == "env_kwargs touch in a list":
        problem["env_kwargs"] = {"N": [calls["touch"]]}
    elif case == "env names a module":
        problem["env"], problem["cooperative"] = EVIL, True
    elif case == "env names a stdlib module":
        problem["env"], problem["cooperative"] = "this", True
    elif case == "problem target":
        problem["_target_"] = f"{EVIL}.EvilProblem"
    elif case == "policy target":
        policy["_target_"] = f"{EVIL}.EvilPolicy"
    elif case == "policy nested":
        policy["hidden"] = calls["open"]
    elif case == "optimizer nested":
        optimizer["w"] = calls["open"]
    elif case == "top level":
        cfg["extra"] = calls["touch"]
        cfg["trials"] = calls["open"]
    return cfg


CASES = ("env_kwargs open", "env_kwargs touch in a list", "env names a module",
         "env names a stdlib module", "problem target", "policy target",
         "policy nested", "optimizer nested", "top level")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A small problem=pettingzoo run and its composed config (as plain data)."""
    run_dir = tmp_path_factory.mktemp("zoo_run")
    overrides = ["problem=pettingzoo", "trials=2", "iterations=2", "n_particles=3",
                 "problem.n_episodes=2", "problem.heldout_episodes=3", "quiet=true"]
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    run(cfg, run_dir)
    return run_dir, OmegaConf.to_container(cfg, resolve=True)


@pytest.fixture
def hostile(tmp_path, monkeypatch):
    """A victim file, a marker path and an importable module that tells on itself."""
    code = tmp_path / "code"
    code.mkdir()
    (code / f"{EVIL}.py").write_text(EVIL_SOURCE)
    monkeypatch.syspath_prepend(str(code))
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    marker = tmp_path / "touched"
    yield victim, marker, code
    sys.modules.pop(EVIL, None)


def _nothing_ran(victim: Path, marker: Path, code: Path) -> None:
    assert victim.read_text() == "precious"
    assert not marker.exists()
    assert not (code / "IMPORTED").exists() and not (code / "CALLED").exists()
    assert EVIL not in sys.modules


def test_no_reader_runs_what_a_crafted_snapshot_names(
    finished_run, hostile, tmp_path, capsys
):
    """A multirun directory whose jobs hold one crafted snapshot each, read by every
    reader: the pettingzoo report and read_results per job, figures, sweep and the
    paper report over the whole directory."""
    source, config = finished_run
    victim, marker, code = hostile
    sweep_dir = tmp_path / "sweep"
    jobs = [sweep_dir / str(i) for i in range(len(CASES))]
    for job, case in zip(jobs, CASES, strict=True):
        shutil.copytree(source, job)
        (job / ".hydra").mkdir(exist_ok=True)
        snapshot = crafted(config, case, victim, marker)
        (job / ".hydra" / "config.yaml").write_text(yaml.safe_dump(snapshot))
    for job, case in zip(jobs, CASES, strict=True):
        assert report_cli.main(["pettingzoo", str(job)]) == 2, case
        refusal = capsys.readouterr().err.strip()
        assert "\n" not in refusal and refusal.startswith("error: "), (case, refusal)
        assert str(job / ".hydra" / "config.yaml") in refusal, (case, refusal)
        assert set(api.read_results(job)) >= {"trials", "iterations"}
        _nothing_ran(victim, marker, code)
    for argv in (["figures", str(sweep_dir)], ["sweep", str(sweep_dir)],
                 ["paper", "--study", f"tiger={sweep_dir}",
                  "--out", str(tmp_path / "paper")]):
        try:
            report_cli.main(argv)
        except (SystemExit, ValueError):
            pass  # a refusal is fine (the paper report wants Tiger); running is not
        _nothing_ran(victim, marker, code)


def test_the_leaderboard_report_runs_nothing_a_job_snapshot_names(
    hostile, tmp_path, capsys
):
    victim, marker, code = hostile
    root = tmp_path / "results"
    root.mkdir()
    write_study(root, {("c", "pso"): [1.0, 2.0], ("c", "random"): [0.5, 1.0]})
    calls = _calls(victim, marker)
    for job in root.glob("runs/*/*"):
        (job / ".hydra").mkdir()
        (job / ".hydra" / "config.yaml").write_text(yaml.safe_dump({
            "problem": {"_target_": f"{EVIL}.EvilProblem", "env": EVIL,
                        "env_kwargs": {"x": calls["open"]}},
            "optimizer": calls["touch"],
        }))
    spec = importlib.util.spec_from_file_location(
        "make_leaderboard", REPO / "scripts" / "make_leaderboard.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.main(["size=quick", "--report-only", "--results", str(root),
                 "--out", str(tmp_path / "report")])
    _nothing_ran(victim, marker, code)


def test_the_pettingzoo_report_of_an_honest_run_is_made_from_plain_data(
    finished_run, tmp_path
):
    source, config = finished_run
    run_dir = tmp_path / "run"
    shutil.copytree(source, run_dir)
    (run_dir / ".hydra").mkdir(exist_ok=True)
    (run_dir / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    assert report_cli.main(["pettingzoo", str(run_dir)]) == 0
    assert (run_dir / "baselines.csv").is_file()


def test_no_reader_module_both_reads_a_snapshot_and_builds_from_it():
    """The static form of the rule: no module of the readers both reads a config
    snapshot and builds what it names (the patterns are spelled in pieces, so this
    file does not match them itself)."""
    reads = re.compile("|".join(["OmegaConf" + r"\.load", r"\.hy" + "dra/config",
                                 r'"\.hy' + 'dra"', "SNAP" + "SHOT"]))
    calls = re.compile("|".join(["instan" + "tiate", "import" + "_module",
                                 "bui" + r"ld\(", "get" + "_class", "__im" + "port__"]))
    both = []
    for directory in READER_DIRS:
        for path in (REPO / directory).rglob("*.py"):
            text = path.read_text()
            if reads.search(text) and calls.search(text):
                both.append(str(path.relative_to(REPO)))
    assert both == []
