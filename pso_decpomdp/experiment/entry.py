"""Console entry point of ``decpomdp-pso``: signals first, then one line per error.

SIGTERM is handled before numpy, Hydra or the package are imported (see signals.py).
Errors Hydra raises before a run starts (a bad override, a run directory that cannot
be created) end with one line naming the key or file and exit status 2, instead of
Hydra's multi-line report; ``HYDRA_FULL_ERROR=1`` still shows the whole traceback.
"""

from __future__ import annotations

import os
import sys

from pso_decpomdp.rundir import signals


def _one_line(err: BaseException) -> str:
    """The first line of an error, with the key OmegaConf names, if any."""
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


def main() -> None:
    """``decpomdp-pso``: run the Hydra app; SIGTERM/Ctrl-C end with status 130."""
    signals.install()
    full_error = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ["HYDRA_FULL_ERROR"] = (
        "1"  # let errors reach us instead of Hydra's report
    )
    try:
        from hydra.errors import HydraException
        from omegaconf.errors import OmegaConfBaseException

        from pso_decpomdp.experiment import cli

        cli.main()
    except KeyboardInterrupt:
        print("decpomdp-pso: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    except (HydraException, OmegaConfBaseException) as err:
        if full_error:
            raise
        print(f"decpomdp-pso: error: {_one_line(err)}", file=sys.stderr)
        raise SystemExit(2) from None
    except OSError as err:  # e.g. the run directory cannot be created
        if full_error:
            raise
        where = f" {err.filename}" if err.filename else ""
        print(f"decpomdp-pso: error: cannot write{where}: {err.strerror or err} "
              "(check output_root / hydra.run.dir)", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
