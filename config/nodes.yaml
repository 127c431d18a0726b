# Parameters of the three nodes (ROS 2 parameter YAML). Used by
# `ros2 launch racket_impact_ros racket_impact.launch.py` and accepted by
# `racket-impact live --config FILE`. Every key here is a declared parameter
# (a test checks it); see the README tables for ranges and meaning.
accel_stream:
  ros__parameters:
    source: sim
    rate_factor: 1.0
    sample_rate_hz: 20000.0
    block_duration_s: 0.01
    strokes: 20
    seed: 1
    session_preset: default_lab
    sensor_set: lab
    grip_encoding: block
    wrist_encoding: block
    elbow_encoding: block
    qos_depth: 0            # 0: 1000 for block, 20000 for imu topics
    qos_reliable: true
    wait_for_subscribers: 1
impact_predictor:
  ros__parameters:
    racket: seed_graphite
    ball: itf_standard
    strings: nylon
    arm: adult_male
    layout: paper_layout
    support: free
    pre_trigger_s: 0.010
    post_trigger_s: 0.050
    refractory_s: 0.3
    grip_encoding: block
    wrist_encoding: block
    elbow_encoding: block
    qos_depth: 0            # 0: 1000 for block, 20000 for imu topics
    qos_reliable: true
    early_estimate: true    # start the inverse estimate once the data reach about 24 ms after the onset
    child_process: true     # run the estimate and the record in a child process (own interpreter)
    realtime_priority: 0    # SCHED_FIFO priority of the node and its child processes (0: normal; needs rtprio)
shock_report:
  ros__parameters:
    racket: seed_graphite
    summary_period_s: 1.0
    waveform_timeout_s: 2.0
    output_dir: ""
    record_dir: ""
    record_storage: mcap
    record_segment_s: 10.0
