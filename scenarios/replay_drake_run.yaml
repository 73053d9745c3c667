# Replays a recorded Drake run of scenarios/periodic.yaml through the same metrics, as a check
# that the replay path gives back what the simulator recorded. Record the run first, from the
# project root:
#   undulate run scenarios/periodic.yaml --backend drake          # writes runs/periodic-drake/
#   undulate run scenarios/replay_drake_run.yaml --backend replay
# Each trial replays one stored trajectory, in the order of the sorted shard files; outcomes are
# the recorded ones and the time base is the run's own samples, so the tables match the Drake
# run's. To replay another run: backends.replay.files=path/to/run/shards/c0000/*.h5
name: replay_drake_run
description: A recorded Drake run of the periodic channel, replayed (round-trip check).
terrain:
  kind: aubry_andre
  perturbing_top_height_d: 0.0
trials:
  count: 4
  seed: 1
backends:
  replay:
    reader: trajectory_h5
    files: ../runs/periodic-drake/shards/c0000/*.h5  # relative to this file
    rate_Hz: log
