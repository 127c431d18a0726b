rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    racket_impact/session: '{"arm": "adult_male", "ball": "itf_standard", "duration_s":
      3.402402111584105, "layout": "paper_layout", "n_samples": 68048, "n_strokes":
      3, "params_source": "sim.yaml", "plan": {"ball_speed_mean_mps": 12.0, "ball_speed_sd_mps":
      3.0, "duration_s": 0.0, "frame_hit_fraction": 0.0, "lateral_sd_m": 0.025, "lead_in_s":
      0.5, "location_offset_m": 0.0, "location_sd_m": 0.01, "n_strokes": 3, "racket_angular_velocity_mean_radps":
      17.0, "racket_angular_velocity_sd_radps": 2.5, "sample_rate_hz": null, "seed":
      11, "sensor_set": "lab", "spacing_max_s": 1.1, "spacing_min_s": 0.9, "start_ns":
      0, "string_tension_lb": 60.0, "string_tension_sd_lb": 0.0, "strokes": null,
      "support": "hand", "tail_s": 0.6}, "racket": "seed_graphite", "sample_rate_hz":
      20000.0, "sensor_bias_mps2": {"elbow": [0.03674897938523172, 0.060918380005797496,
      0.1230942885532454], "grip": [-0.07792816317723208, 0.048202526329800516, -0.0073368447056746736],
      "wrist": [-0.048455351443596896, -0.009347946862614732, 0.03966925455457502]},
      "sensor_models": {"elbow": {"adc_bits": 16.0, "bandwidth_hz": 5000.0, "bias_sigma_mps2":
      0.05, "dropout_mean_samples": 20.0, "dropout_rate_per_s": 0.0, "jitter_rms_ns":
      200.0, "mount_damping_ratio": 0.4, "mount_frequency_hz": 300.0, "mount_height_m":
      0.0, "noise_density_mps2_per_rthz": 0.002, "range_g": 200.0}, "grip": {"adc_bits":
      16.0, "bandwidth_hz": 10000.0, "bias_sigma_mps2": 0.05, "dropout_mean_samples":
      20.0, "dropout_rate_per_s": 0.0, "jitter_rms_ns": 200.0, "mount_damping_ratio":
      0.3, "mount_frequency_hz": 0.0, "mount_height_m": 0.015, "noise_density_mps2_per_rthz":
      0.002, "range_g": 1000.0}, "wrist": {"adc_bits": 16.0, "bandwidth_hz": 5000.0,
      "bias_sigma_mps2": 0.05, "dropout_mean_samples": 20.0, "dropout_rate_per_s":
      0.0, "jitter_rms_ns": 200.0, "mount_damping_ratio": 0.4, "mount_frequency_hz":
      400.0, "mount_height_m": 0.0, "noise_density_mps2_per_rthz": 0.002, "range_g":
      200.0}}, "simulator": "racket_impact_ros.sim", "start_ns": 0, "strings": "nylon",
      "version": 1}'
  duration:
    nanoseconds: 3392400000
  files:
  - duration:
      nanoseconds: 3392400000
    message_count: 1026
    path: clean_centre_mcap.mcap
    starting_time:
      nanoseconds_since_epoch: 9950000
  message_count: 1026
  relative_file_paths:
  - clean_centre_mcap.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 9950000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 341
    topic_metadata:
      name: /racket/grip/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 341
    topic_metadata:
      name: /arm/wrist/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 341
    topic_metadata:
      name: /arm/elbow/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 3
    topic_metadata:
      name: /racket_impact/truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 9
