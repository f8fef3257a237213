# A handful of short runs (4 s each) for the tests and a quick look: the paper's example bend with
# a rear-right burst at 1 s (the base file's burst, moved), IESP and none, two mu_burst values.
name: smoke
description: smoke test, 4 short runs
base: smoke_base.yaml
timeout: 300
vary:
  mu_burst: [0.05, 0.4]
  controller: [iesp, none]
