"""Shared fixtures: tiny sizes, seeded Generators, and the command run in a temp dir.

``run_cli`` runs the command in this process, as Hydra's project templates test an
app: the config is composed with Hydra's compose API (same overrides, same config
module), HydraConfig is set as Hydra's ``run_job`` sets it, and the app's task function
is called with that config, inside the console entry's error handling. That is the
command without a new interpreter, its imports and its compile (about 2 s each).
``run_command`` starts the installed ``decpomdp-pso`` for the tests where the process
boundary is the point: signals, locks held by another process, the console script.
"""

from __future__ import annotations

import contextlib
import copy
import io
import logging
import os
import signal
import subprocess
import sys
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from pso_decpomdp.experiment.config import register_schemas

register_schemas()  # tests compose any option through Hydra's compose API

REPO = Path(__file__).resolve().parents[1]
CLI = Path(sys.executable).parent / "decpomdp-pso"


@pytest.fixture(autouse=True, scope="session")
def _own_cache_dir(tmp_path_factory):
    """The benchmark listing's bound cache in a temporary directory, never the
    user's (the commands the tests start inherit it)."""
    os.environ["DECPOMDP_PSO_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@dataclass
class Finished:
    """What a finished command left: the fields of subprocess.CompletedProcess."""

    args: list[str]
    returncode: int
    stdout: str
    stderr: str


def _argv(overrides: tuple[str, ...], cwd: Path) -> list[str]:
    flags = [o for o in overrides if o.startswith("-")]  # argparse wants flags first
    rest = [o for o in overrides if not o.startswith("-")]
    return [*flags, f"output_root={cwd / 'outputs'}", "quiet=true", *rest]


def run_command(*overrides: str, cwd: Path, timeout: float = 300
                ) -> subprocess.CompletedProcess:
    """Run the installed ``decpomdp-pso`` in a new process, output under ``cwd``."""
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    return subprocess.run(
        [str(CLI), *_argv(overrides, cwd)],
        check=False, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env,
    )


def _compose_and_run(overrides: list[str]) -> None:
    """One run of the app as ``hydra.main`` does it: compose, set HydraConfig and
    the run directory, configure logging, call the task function."""
    from hydra import compose, initialize_config_module
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.utils import configure_log
    from omegaconf import open_dict, read_write

    from pso_decpomdp.experiment import cli

    cli.register_schemas(cli.registry.chosen(overrides))  # as cli.main does first
    cli.started = False  # composing, as in a new process
    job_name = Path(cli.__file__).stem  # what hydra.main names the job (cli.log)
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3",
                                  job_name=job_name):
        cfg = compose("config", overrides=overrides, return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    out_dir = Path(str(cfg.hydra.run.dir)).absolute()
    with read_write(cfg.hydra.runtime), open_dict(cfg.hydra.runtime):
        cfg.hydra.runtime.output_dir = str(out_dir)
    HydraConfig.instance().set_config(cfg)
    out_dir.mkdir(parents=True, exist_ok=True)
    configure_log(cfg.hydra.job_logging, cfg.hydra.verbose)
    task_cfg = copy.deepcopy(cfg)
    with read_write(task_cfg), open_dict(task_cfg):
        del task_cfg["hydra"]
    cli._hydra_main(task_cfg)  # hydra.main's cfg_passthrough: the task function


@contextlib.contextmanager
def _isolated(cwd: Path):
    """The process state a command run changes, restored afterwards: working
    directory, environment, signal handlers and the flags of rundir.signals,
    logging, Hydra's singletons."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    from pso_decpomdp.experiment import config
    from pso_decpomdp.rundir import signals

    old_cwd, old_env = os.getcwd(), dict(os.environ)
    old_hydra, old_hydra_cfg = GlobalHydra.instance().hydra, HydraConfig.instance().cfg
    GlobalHydra.instance().clear()  # a caller's compose context comes back afterwards
    handled = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
    handlers = {s: signal.getsignal(s) for s in handled}
    flags = (signals._received, signals._deferring, signals._armed, signals._forwarder)
    old_flags = [list(f) for f in flags]
    root = logging.getLogger()
    old_handlers, old_level = list(root.handlers), root.level
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(old_cwd)
        os.environ.clear()
        os.environ.update(old_env)
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        for flag, value in zip(flags, old_flags, strict=True):
            flag[:] = value
        for handler in root.handlers:
            if handler not in old_handlers:
                handler.close()
        root.handlers[:] = old_handlers
        root.setLevel(old_level)
        HydraConfig.instance().cfg = old_hydra_cfg
        GlobalHydra.instance().hydra = old_hydra
        # A sweep's results come back from launcher workers through cloudpickle,
        # which rewrites the (dynamic) schema classes in place, list defaults lost:
        # the next run derives them afresh, as a new process would.
        config._derived.cache_clear()


def run_cli(*overrides: str, cwd: Path, timeout: float = 300,
            env: dict[str, str] | None = None) -> Finished:
    """The command in this process, with ``env`` added to the environment (``timeout``
    is for ``run_command``'s signature: nothing here waits on another process).

    A single run goes through Hydra's compose API and the task function; a multirun
    (``-m``) through the console entry's ``main`` with these arguments, since sweeps
    are Hydra's launcher's business. Both end as the command does: one line on stderr
    and the exit status for a refused config, 130 for an interrupt.
    """
    from pso_decpomdp.experiment import entry

    argv = _argv(overrides, cwd)
    out, err = io.StringIO(), io.StringIO()
    status = 0
    with _isolated(cwd), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        os.environ.update({"HYDRA_FULL_ERROR": "0", **(env or {})})
        try:
            if any(a.startswith("-") for a in argv):
                sys_argv = sys.argv
                sys.argv = ["decpomdp-pso", *argv]
                try:
                    entry.main()
                finally:
                    sys.argv = sys_argv
            else:
                with entry.one_line_errors(full_error=False):
                    _compose_and_run(argv)
        except SystemExit as stop:
            code = stop.code
            status = code if isinstance(code, int) else (0 if code is None else 1)
            if isinstance(code, str):
                print(code, file=sys.stderr)
        except Exception:  # noqa: BLE001 (what Python does at the top of a process)
            traceback.print_exc()
            status = 1
    return Finished(["decpomdp-pso", *argv], status, out.getvalue(), err.getvalue())


def _show_warnings_on_stderr() -> None:
    """Warnings printed as a new process prints them (pytest would record them)."""
    warnings.simplefilter("default")
    for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                     ResourceWarning):
        warnings.filterwarnings("ignore", category=category)
    warnings.showwarning = (
        lambda message, category, filename, lineno, file=None, line=None:
        sys.stderr.write(
            warnings.formatwarning(message, category, filename, lineno, line))
    )


def run_report(*args: str) -> Finished:
    """``decpomdp-pso-report`` in this process: its ``main`` with these arguments."""
    from pso_decpomdp.report.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            warnings.catch_warnings():
        _show_warnings_on_stderr()
        try:
            status = main(list(args))
        except SystemExit as stop:  # argparse refusing the arguments
            status = stop.code if isinstance(stop.code, int) else 1
    return Finished(["decpomdp-pso-report", *args], status, out.getvalue(),
                    err.getvalue())


def run_dirs(root: Path) -> list[Path]:
    """Every directory below ``root`` that holds a trials.csv."""
    return sorted(p.parent for p in root.rglob("trials.csv"))
