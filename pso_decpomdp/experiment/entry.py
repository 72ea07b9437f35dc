"""Console entry point of ``decpomdp-pso``: signals first, then one line per error.

SIGTERM is handled before numpy, Hydra or the package are imported (see signals.py).
Errors Hydra raises before a run starts (a bad override, a run directory that cannot
be created) end with one line naming the key or file and exit status 2, instead of
Hydra's multi-line report; ``HYDRA_FULL_ERROR=1`` still shows the whole traceback.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from pso_decpomdp.rundir import signals


def one_line(err: BaseException) -> str:
    """The first line of an error, with the key OmegaConf names, if any; an unknown
    choice or key gets the valid ones instead (experiment/suggest.py)."""
    from pso_decpomdp.experiment import suggest

    listed = suggest.unknown_choice(str(err)) or suggest.unknown_key(
        str(err), err.__cause__)
    if listed:
        return listed
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    text = lines[0] if lines else type(err).__name__
    cause = err.__cause__
    if cause is not None and cause is not err and str(cause).strip():
        cause_lines = str(cause).strip().splitlines()
        if cause_lines[0] not in text:
            text = f"{text}: {cause_lines[0]}"
    key = getattr(err, "full_key", None) or getattr(cause, "full_key", None)
    if key and key not in text:
        text = f"{key}: {text}"
    return text if len(text) <= 400 else text[:400] + "..."


@contextmanager
def one_line_errors(full_error: bool) -> Iterator[None]:
    """Turn what escapes the app into one line and an exit status: 130 for SIGTERM or
    Ctrl-C, 2 for a config Hydra or OmegaConf refused or a directory that cannot be
    written, or any error while Hydra composes the config (before the task
    function runs). ``full_error`` lets the refusals through with their traceback."""
    refused: tuple[type[BaseException], ...] = ()
    try:
        from hydra.errors import HydraException
        from omegaconf.errors import OmegaConfBaseException

        refused = (HydraException, OmegaConfBaseException)
        yield
    except KeyboardInterrupt:
        print("decpomdp-pso: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    except Exception as err:
        cli = sys.modules.get("pso_decpomdp.experiment.cli")
        composing = cli is not None and not cli.started  # e.g. OmegaConf's asserts
        if full_error or not (composing or isinstance(err, (*refused, OSError))):
            raise
        # Hydra's MissingConfigException is an OSError too: a refusal first.
        if isinstance(err, refused) or not isinstance(err, OSError):
            print(f"decpomdp-pso: error: {one_line(err)}", file=sys.stderr)
        else:  # e.g. the run directory cannot be created
            where = f" {err.filename}" if err.filename else ""
            print(f"decpomdp-pso: error: cannot write{where}: {err.strerror or err} "
                  "(check output_root / hydra.run.dir)", file=sys.stderr)
        raise SystemExit(2) from None


def main() -> None:
    """``decpomdp-pso``: run the Hydra app; SIGTERM/Ctrl-C end with status 130."""
    signals.install()
    full_error = os.environ.get("HYDRA_FULL_ERROR") == "1"
    # Let errors reach us instead of Hydra's report.
    os.environ["HYDRA_FULL_ERROR"] = "1"
    with one_line_errors(full_error):
        from pso_decpomdp.experiment import cli

        cli.main()


if __name__ == "__main__":
    main()
