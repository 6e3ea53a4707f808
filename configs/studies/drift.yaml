# Drift of the shipped pipelines over 10 simulated 30 s surveys (seeds 1-10):
#   build/bin/perch study run configs/studies/drift.yaml --out runs/drift -j 2
# About 10 minutes on 2 cores; docs/study.md has the results. Paths are relative to this file.
name: drift
flights:
  - {name: survey30, scenario: ../sim/survey.yaml, duration_s: 30, seed_range: [1, 10]}
pipelines:
  - {name: vo, config: ../vo.yaml}
  - {name: vio, config: ../vio.yaml}
  - {name: vio_icp, config: ../vio_icp.yaml}
  - {name: vio_icp_batch, config: ../vio_icp_batch.yaml}
baseline: vo
compare: [keyframe_ate_m, frame_ate_m, keyframe_drift_pc]
