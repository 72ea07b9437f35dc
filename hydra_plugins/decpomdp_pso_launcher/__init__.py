"""Hydra takes launchers only from the ``hydra_plugins`` namespace: the project's
SLURM launcher (pso_decpomdp/experiment/slurm_launcher.py) under its name there.

An editable install is not found by Hydra's plugin scan, so ``decpomdp-pso``
registers it itself when the command line chooses ``hydra/launcher=slurm``
(experiment/cli.py).
"""

from pso_decpomdp.experiment import slurm_launcher


class SlurmLauncher(slurm_launcher.SlurmLauncher):
    """``hydra/launcher=slurm`` (conf/hydra/launcher/slurm.yaml)."""
