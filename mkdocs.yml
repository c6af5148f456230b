# The manual. `make docs` builds it into build/site with --strict (scripts/build_docs.py
# first writes the generated pages: the command's flags, the solver options, the tutorials).
site_name: platoon
site_description: Exact optimisation and benchmarking of the multi-fleet platoon matching game
docs_dir: docs
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - One instance: guide/one-instance.md
      - Studies of your own: guide/studies.md
      - Instance-file studies: guide/instance-files.md
      - A day at a hub: guide/hub-day.md
      - Fleet owners: guide/fleets.md
      - Where play ends: guide/dynamics.md
      - Logit equilibria: guide/logit.md
      - Worst-case search: guide/worst-case.md
      - Clusters (MPI, shards, Slurm): guide/clusters.md
      - Python: guide/python.md
  - Tutorials:
      - Overview: tutorials/index.md
      - 1. First steps: tutorials/01-first-steps.md
      - 2. A study of your own: tutorials/02-a-study-of-your-own.md
      - 3. Fleets, dynamics, logit: tutorials/03-fleets-dynamics-logit.md
  - Reference:
      - The command: reference/command.md
      - Solver options: reference/solvers.md
      - Formats and rules: formats.md
      - Errors: reference/errors.md
  - Explanation:
      - The model and its rules: explanation/model.md
      - What the answers promise: explanation/guarantees.md
      - How the solvers work: explanation/solvers.md
      - Where this differs from the paper: explanation/paper.md
      - The network game (hubs): explanation/network-game.md
  - Benchmarks: benchmarks.md
  - Developers: developers.md
