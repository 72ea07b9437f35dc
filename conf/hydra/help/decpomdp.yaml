# decpomdp-pso --help: our own screen (Hydra's help template, chosen in
# conf/config.yaml); ${decpomdp_options:} lists the registry's options
# (pso_decpomdp/experiment/help.py).
app_name: decpomdp-pso
header: ""
footer: ""
template: |
  decpomdp-pso: search one policy per agent of a decentralized POMDP (Dec-POMDP) by
  particle swarm optimization or another searcher, at a budget counted in evaluated
  policies; runs independent trials and writes each one's result as CSV rows.

  Usage: decpomdp-pso [KEY=VALUE ...]          one run
         decpomdp-pso -m KEY=A,B [KEY=VALUE ...]  a sweep: one job per value, then a
                                                 table that compares the jobs

  ${decpomdp_options:}

  Common keys: trials, evaluations (the budget per trial), n_particles, iterations,
  seed, n_jobs, quiet; problem.horizon, problem.instance (problem=dpomdp; the
  bundled benchmarks: decpomdp-pso-report benchmarks). --cfg job prints every key
  with its value; the docs: docs/usage.md.

  Examples:
    decpomdp-pso problem=dectiger problem.horizon=3 trials=5
    decpomdp-pso -m problem=tiger optimizer=pso,random trials=20
    decpomdp-pso problem=dpomdp problem.instance=GridSmall problem.horizon=3 optimizer=dice

  Results: outputs/<date>/<time>_<id>/ (trials.csv, iterations.csv, summary lines at
  the end of the run), a sweep's jobs under outputs/multirun/<date>/<time>_<id>/<job>/
  with its sweep.csv; output_root=DIR puts them elsewhere. Figures:
  decpomdp-pso-report figures DIR.

  Flags: -m (a sweep), --cfg job (print the composed config), --info defaults
  (which YAML set what), --hydra-help (Hydra's own flags: shell completion, ...).
