# vio.yaml followed by batch smoothing of the whole flight with all factors.
extends: vio.yaml
backend:
  batch:
    enabled: true
    solver:
      type: sparse_schur
      max_iterations: 30
      num_threads: 1
      function_tolerance: 1.0e-4  # docs/backend.md: solver tolerances
      deterministic: true
