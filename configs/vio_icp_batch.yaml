# vio_icp.yaml followed by batch smoothing of the whole flight with all factors.
extends: vio_icp.yaml
backend:
  batch:
    enabled: true
