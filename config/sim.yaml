# Lab simulator: the hidden physics of the "real" racket, ball, hand, arm and
# sensors (racket_impact_ros.sim). The predictor never reads this file.
# Physical specifications the lab owns (racket mass/CoM/I_G0/geometry, arm
# segments, sensor positions, string material and tension) come from the
# other preset files; this file holds what a lab would NOT know.
# Units: SI unless the key says otherwise. YAML floats need a dot and a signed
# exponent (3.0e+5).
#
# Presets defined here:
#   frames:       seed_graphite, wood_1980s, default (fallback for other rackets)
#   balls:        itf_standard, default
#   sensor_sets:  lab           - 20 kHz, +-1000 g grip / +-200 g arm, low noise, skin-mounted arm sensors
#                 noisy         - 20 kHz, high noise, +-50 g range (big hits saturate), 12 bit, dropouts
#                 consumer_imu  - 1 kHz MEMS IMU: +-16 g, 400 Hz DLPF, 16 bit, timing jitter, rare dropouts
#   sessions:     default_lab, noisy, consumer_imu, tap_test (held), modal_test (freely suspended)
/**:
  ros__parameters:
    sim:
      frames:
        # EI/GJ tabulated at fractions of the racket length (0 = grip end).
        # Seed frame (with the stringbed mass): free-free bending 141/407/771/1313 Hz,
        # nodes of mode 1 at 0.146 m and 0.542 m, torsion 386 Hz; hand-held 125 Hz.
        seed_graphite:
          n_elements: 30
          handle_length_m: 0.19
          strings_mass_kg: 0.016
          ei_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          ei_nm2: [238.0, 238.0, 210.0, 165.0, 137.0, 100.0]
          gj_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          gj_nm2: [200.0, 200.0, 240.0, 240.0, 200.0, 120.0]
          bending_damping_ratio: 0.006
          torsion_damping_ratio: 0.010
        wood_1980s:
          n_elements: 30
          handle_length_m: 0.19
          strings_mass_kg: 0.016
          ei_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          ei_nm2: [140.0, 140.0, 115.0, 85.0, 70.0, 55.0]
          gj_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          gj_nm2: [120.0, 120.0, 140.0, 140.0, 110.0, 70.0]
          bending_damping_ratio: 0.015
          torsion_damping_ratio: 0.020
        default:
          # unknown rackets: this EI shape scaled by the preset's flexural_rigidity_nm2
          n_elements: 30
          handle_length_m: 0.19
          strings_mass_kg: 0.016
          ei_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          ei_nm2: [238.0, 238.0, 210.0, 165.0, 137.0, 100.0]
          gj_x_fraction: [0.0, 0.28, 0.45, 0.6, 0.8, 1.0]
          gj_nm2: [200.0, 200.0, 240.0, 240.0, 200.0, 120.0]
          bending_damping_ratio: 0.008
          torsion_damping_ratio: 0.012
          scale_ei_by_preset: 1.0
      balls:
        # Loading F = k x^n; unloading below x_max with a loss fraction rising
        # from loss_small to loss_large over loss_scale_m of deformation.
        # Rigid wall COR 0.745 / 0.68 / 0.63 at 7 / 15 / 30 m/s (ITF drop test
        # 254 cm -> 141 cm); clamped head 0.79-0.85 over 15-40 m/s, 40-60 lb.
        itf_standard:
          stiffness_coefficient: 3.0e+5
          exponent: 1.5
          loss_small: 0.12
          loss_large: 0.75
          loss_scale_m: 0.01
          rim_extra_loss: 0.35
        default:
          stiffness_coefficient: 3.0e+5
          exponent: 1.5
          loss_small: 0.12
          loss_large: 0.75
          loss_scale_m: 0.01
          rim_extra_loss: 0.35
      stringbed:
        main_strings_engaged: 7.0
        cross_strings_engaged: 7.0
        effective_mass_kg: 0.004
        damping_ratio: 0.02
        min_segment_m: 0.012
      arm:
        hand_span_m: 0.09
        grip_springs: 5
        grip_stiffness_n_per_m: 3.0e+5
        grip_damping_ns_per_m: 10.0
        grip_torsional_stiffness_nm_per_rad: 30.0
        grip_torsional_damping_nms_per_rad: 0.05
        hand_radius_of_gyration_m: 0.045
        hand_roll_inertia_kgm2: 1.5e-3
        pronation_stiffness_nm_per_rad: 10.0
        pronation_damping_nms_per_rad: 0.2
        wrist_joint_from_grip_point_m: 0.07
        wrist_stiffness_nm_per_rad: 25.0
        wrist_damping_nms_per_rad: 1.5
        elbow_stiffness_nm_per_rad: 60.0
        elbow_damping_nms_per_rad: 5.0
        shoulder_stiffness_nm_per_rad: 150.0
        shoulder_damping_nms_per_rad: 20.0
        shoulder_translational_stiffness_n_per_m: 3.0e+4
        shoulder_translational_damping_ns_per_m: 600.0
        free_suspension_hz: 1.0
      integration:
        contact_rate_hz: 2.0e+5
        max_contact_s: 0.02
        response_window_s: 0.5
        taper_s: 0.05
        mode_cutoff_hz: 2.0e+4
        anti_alias_fraction: 0.4
        anti_alias_order: 8
      swing:
        forward_swing_s: 0.25
        follow_through_s: 0.35
        tilt_at_impact_deg: 10.0
        tilt_swing_deg: 15.0
        face_roll_deg: 5.0
        idle_motion_mps2: 0.3
        idle_motion_hz: 1.2
      sensor_sets:
        lab:
          description: "Lab: piezoelectric grip accelerometer, skin-mounted wrist/elbow accelerometers, 20 kHz"
          sample_rate_hz: 20000.0
          grip: {bandwidth_hz: 10000.0, mount_frequency_hz: 0.0, noise_density_mps2_per_rthz: 0.002, range_g: 1000.0, adc_bits: 16, bias_sigma_mps2: 0.05, jitter_rms_ns: 200.0, dropout_rate_per_s: 0.0, dropout_mean_samples: 20.0, mount_height_m: 0.015}
          wrist: {bandwidth_hz: 5000.0, mount_frequency_hz: 400.0, mount_damping_ratio: 0.4, noise_density_mps2_per_rthz: 0.002, range_g: 200.0, adc_bits: 16, bias_sigma_mps2: 0.05, jitter_rms_ns: 200.0, dropout_rate_per_s: 0.0, dropout_mean_samples: 20.0, mount_height_m: 0.0}
          elbow: {bandwidth_hz: 5000.0, mount_frequency_hz: 300.0, mount_damping_ratio: 0.4, noise_density_mps2_per_rthz: 0.002, range_g: 200.0, adc_bits: 16, bias_sigma_mps2: 0.05, jitter_rms_ns: 200.0, dropout_rate_per_s: 0.0, dropout_mean_samples: 20.0, mount_height_m: 0.0}
        noisy:
          description: "Stress set: high noise, +-50 g grip range (big hits saturate), 12 bit, jitter, dropouts"
          sample_rate_hz: 20000.0
          grip: {bandwidth_hz: 8000.0, noise_density_mps2_per_rthz: 0.05, range_g: 50.0, adc_bits: 12, bias_sigma_mps2: 0.5, jitter_rms_ns: 2000.0, dropout_rate_per_s: 0.5, dropout_mean_samples: 60.0, mount_height_m: 0.015}
          wrist: {bandwidth_hz: 4000.0, mount_frequency_hz: 250.0, mount_damping_ratio: 0.3, noise_density_mps2_per_rthz: 0.05, range_g: 30.0, adc_bits: 12, bias_sigma_mps2: 0.5, jitter_rms_ns: 2000.0, dropout_rate_per_s: 0.5, dropout_mean_samples: 60.0, mount_height_m: 0.0}
          elbow: {bandwidth_hz: 4000.0, mount_frequency_hz: 200.0, mount_damping_ratio: 0.3, noise_density_mps2_per_rthz: 0.05, range_g: 20.0, adc_bits: 12, bias_sigma_mps2: 0.5, jitter_rms_ns: 2000.0, dropout_rate_per_s: 0.5, dropout_mean_samples: 60.0, mount_height_m: 0.0}
        consumer_imu:
          description: "Consumer MEMS IMU: 1 kHz, +-16 g, 400 Hz digital low-pass, 16 bit"
          sample_rate_hz: 1000.0
          grip: {bandwidth_hz: 400.0, noise_density_mps2_per_rthz: 0.003, range_g: 16.0, adc_bits: 16, bias_sigma_mps2: 0.3, jitter_rms_ns: 20000.0, dropout_rate_per_s: 0.05, dropout_mean_samples: 5.0, mount_height_m: 0.015}
          wrist: {bandwidth_hz: 400.0, mount_frequency_hz: 300.0, mount_damping_ratio: 0.4, noise_density_mps2_per_rthz: 0.003, range_g: 16.0, adc_bits: 16, bias_sigma_mps2: 0.3, jitter_rms_ns: 20000.0, dropout_rate_per_s: 0.05, dropout_mean_samples: 5.0, mount_height_m: 0.0}
          elbow: {bandwidth_hz: 400.0, mount_frequency_hz: 250.0, mount_damping_ratio: 0.4, noise_density_mps2_per_rthz: 0.003, range_g: 16.0, adc_bits: 16, bias_sigma_mps2: 0.3, jitter_rms_ns: 20000.0, dropout_rate_per_s: 0.05, dropout_mean_samples: 5.0, mount_height_m: 0.0}
      sessions:
        default_lab:
          description: "24 forehand drives, 2-4 s apart, centre-concentrated hits, 5% frame hits"
          sensor_set: lab
          n_strokes: 24
          lead_in_s: 1.0
          spacing_min_s: 2.0
          spacing_max_s: 4.0
          ball_speed_mean_mps: 12.0
          ball_speed_sd_mps: 3.0
          racket_angular_velocity_mean_radps: 17.0
          racket_angular_velocity_sd_radps: 2.5
          location_offset_m: 0.0
          location_sd_m: 0.035
          lateral_sd_m: 0.025
          frame_hit_fraction: 0.05
          string_tension_lb: 60.0
        noisy:
          description: "Same strokes on the noisy sensor set, harder hits, 15% frame hits"
          sensor_set: noisy
          n_strokes: 24
          ball_speed_mean_mps: 15.0
          racket_angular_velocity_mean_radps: 20.0
          frame_hit_fraction: 0.15
          location_sd_m: 0.05
          lateral_sd_m: 0.035
        consumer_imu:
          description: "Club session on a consumer IMU at 1 kHz"
          sensor_set: consumer_imu
          n_strokes: 24
        tap_test:
          description: "Slow, centred impacts (no swing) on the racket held in the hand, for modal identification"
          sensor_set: lab
          n_strokes: 10
          ball_speed_mean_mps: 5.0
          ball_speed_sd_mps: 0.5
          racket_angular_velocity_mean_radps: 0.0
          racket_angular_velocity_sd_radps: 0.0
          location_sd_m: 0.02
          lateral_sd_m: 0.01
          frame_hit_fraction: 0.0
        modal_test:
          description: "The paper's modal test: the racket freely suspended, slow impacts spread over the face"
          sensor_set: lab
          support: free
          n_strokes: 10
          ball_speed_mean_mps: 5.0
          ball_speed_sd_mps: 0.5
          racket_angular_velocity_mean_radps: 0.0
          racket_angular_velocity_sd_radps: 0.0
          location_sd_m: 0.05
          lateral_sd_m: 0.01
          frame_hit_fraction: 0.0
