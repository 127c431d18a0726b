rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    racket_impact/session: '{"arm": "adult_male", "ball": "itf_standard", "duration_s":
      4.41608405070631, "layout": "paper_layout", "n_samples": 4416, "n_strokes":
      4, "params_source": "sim.yaml", "plan": {"ball_speed_mean_mps": 12.0, "ball_speed_sd_mps":
      3.0, "duration_s": 0.0, "frame_hit_fraction": 0.05, "lateral_sd_m": 0.025, "lead_in_s":
      0.5, "location_offset_m": 0.0, "location_sd_m": 0.035, "n_strokes": 4, "racket_angular_velocity_mean_radps":
      17.0, "racket_angular_velocity_sd_radps": 2.5, "sample_rate_hz": 1000.0, "seed":
      14, "sensor_set": "consumer_imu", "spacing_max_s": 1.1, "spacing_min_s": 0.9,
      "start_ns": 0, "string_tension_lb": 60.0, "string_tension_sd_lb": 0.0, "strokes":
      null, "support": "hand", "tail_s": 0.6}, "racket": "seed_graphite", "sample_rate_hz":
      1000.0, "sensor_bias_mps2": {"elbow": [-0.1479618465109434, 0.47894691687022845,
      -0.09209088440906461], "grip": [0.3484125402204554, 0.2546751357494058, -0.6137746527542641],
      "wrist": [0.101906546850708, 0.1074591752942825, 0.034214740458333975]}, "sensor_models":
      {"elbow": {"adc_bits": 16.0, "bandwidth_hz": 400.0, "bias_sigma_mps2": 0.3,
      "dropout_mean_samples": 5.0, "dropout_rate_per_s": 0.05, "jitter_rms_ns": 20000.0,
      "mount_damping_ratio": 0.4, "mount_frequency_hz": 250.0, "mount_height_m": 0.0,
      "noise_density_mps2_per_rthz": 0.003, "range_g": 16.0}, "grip": {"adc_bits":
      16.0, "bandwidth_hz": 400.0, "bias_sigma_mps2": 0.3, "dropout_mean_samples":
      5.0, "dropout_rate_per_s": 0.05, "jitter_rms_ns": 20000.0, "mount_damping_ratio":
      0.3, "mount_frequency_hz": 0.0, "mount_height_m": 0.015, "noise_density_mps2_per_rthz":
      0.003, "range_g": 16.0}, "wrist": {"adc_bits": 16.0, "bandwidth_hz": 400.0,
      "bias_sigma_mps2": 0.3, "dropout_mean_samples": 5.0, "dropout_rate_per_s": 0.05,
      "jitter_rms_ns": 20000.0, "mount_damping_ratio": 0.4, "mount_frequency_hz":
      300.0, "mount_height_m": 0.0, "noise_density_mps2_per_rthz": 0.003, "range_g":
      16.0}}, "simulator": "racket_impact_ros.sim", "start_ns": 0, "strings": "nylon",
      "version": 1}'
  duration:
    nanoseconds: 4415000000
  files:
  - duration:
      nanoseconds: 4415000000
    message_count: 13236
    path: imu_1khz_sqlite3.db3
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 13236
  relative_file_paths:
  - imu_1khz_sqlite3.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 4404
    topic_metadata:
      name: /racket/grip/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 4412
    topic_metadata:
      name: /arm/wrist/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 4416
    topic_metadata:
      name: /arm/elbow/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 4
    topic_metadata:
      name: /racket_impact/truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 9
