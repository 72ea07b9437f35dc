"""``python -m pso_decpomdp.report``: see pso_decpomdp.report.cli."""

from pso_decpomdp.report.cli import main

raise SystemExit(main())
