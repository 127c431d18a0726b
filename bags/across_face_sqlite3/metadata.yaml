rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    racket_impact/session: '{"arm": "adult_male", "ball": "itf_standard", "duration_s":
      4.47746085363438, "layout": "paper_layout", "n_samples": 89549, "n_strokes":
      4, "params_source": "sim.yaml", "plan": {"ball_speed_mean_mps": 12.0, "ball_speed_sd_mps":
      3.0, "duration_s": 0.0, "frame_hit_fraction": 0.35, "lateral_sd_m": 0.025, "lead_in_s":
      0.5, "location_offset_m": 0.0, "location_sd_m": 0.06, "n_strokes": 4, "racket_angular_velocity_mean_radps":
      17.0, "racket_angular_velocity_sd_radps": 2.5, "sample_rate_hz": null, "seed":
      12, "sensor_set": "lab", "spacing_max_s": 1.1, "spacing_min_s": 0.9, "start_ns":
      0, "string_tension_lb": 60.0, "string_tension_sd_lb": 0.0, "strokes": null,
      "support": "hand", "tail_s": 0.6}, "racket": "seed_graphite", "sample_rate_hz":
      20000.0, "sensor_bias_mps2": {"elbow": [0.04467344998272735, -0.0007325336176345278,
      -0.012651188715485262], "grip": [-0.0765141008018136, -0.025411128436791094,
      -0.059623264596298686], "wrist": [0.039715270234915556, -0.02627132595138376,
      -0.06078101273523856]}, "sensor_models": {"elbow": {"adc_bits": 16.0, "bandwidth_hz":
      5000.0, "bias_sigma_mps2": 0.05, "dropout_mean_samples": 20.0, "dropout_rate_per_s":
      0.0, "jitter_rms_ns": 200.0, "mount_damping_ratio": 0.4, "mount_frequency_hz":
      300.0, "mount_height_m": 0.0, "noise_density_mps2_per_rthz": 0.002, "range_g":
      200.0}, "grip": {"adc_bits": 16.0, "bandwidth_hz": 10000.0, "bias_sigma_mps2":
      0.05, "dropout_mean_samples": 20.0, "dropout_rate_per_s": 0.0, "jitter_rms_ns":
      200.0, "mount_damping_ratio": 0.3, "mount_frequency_hz": 0.0, "mount_height_m":
      0.015, "noise_density_mps2_per_rthz": 0.002, "range_g": 1000.0}, "wrist": {"adc_bits":
      16.0, "bandwidth_hz": 5000.0, "bias_sigma_mps2": 0.05, "dropout_mean_samples":
      20.0, "dropout_rate_per_s": 0.0, "jitter_rms_ns": 200.0, "mount_damping_ratio":
      0.4, "mount_frequency_hz": 400.0, "mount_height_m": 0.0, "noise_density_mps2_per_rthz":
      0.002, "range_g": 200.0}}, "simulator": "racket_impact_ros.sim", "start_ns":
      0, "strings": "nylon", "version": 1}'
  duration:
    nanoseconds: 4467450000
  files:
  - duration:
      nanoseconds: 4467450000
    message_count: 1348
    path: across_face_sqlite3.db3
    starting_time:
      nanoseconds_since_epoch: 9950000
  message_count: 1348
  relative_file_paths:
  - across_face_sqlite3.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 9950000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 448
    topic_metadata:
      name: /racket/grip/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 448
    topic_metadata:
      name: /arm/wrist/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 448
    topic_metadata:
      name: /arm/elbow/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 4
    topic_metadata:
      name: /racket_impact/truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 9
