# Arm presets (two hinged segments, shoulder fixed; Casolo & Ruggieri).
# Adult male, 73 kg, 1.78 m: segment masses, lengths, centres of mass and
# radii of gyration from de Leva's (1996) adjustment of Zatsiorsky's data.
# shoulder_torque_nm drives the swing model v = L_X sqrt(pi N_s / I_s).
# hand_radius_of_gyration_m (used only by a layout whose wrist sensor sits on
# the wrist joint behind the hand): de Leva's hand, 62.8 % of its 86.2 mm
# segment (wrist joint centre to the third metacarpal head), sagittal axis.
/**:
  ros__parameters:
    arms:
      adult_male:
        description: "Adult male, 73 kg, 1.78 m (de Leva 1996)"
        forearm_mass_kg: 1.18
        forearm_length_m: 0.27
        forearm_com_from_elbow_m: 0.123
        forearm_radius_of_gyration_m: 0.073
        hand_mass_kg: 0.45
        upper_arm_mass_kg: 1.98
        upper_arm_length_m: 0.28
        upper_arm_com_from_shoulder_m: 0.16
        upper_arm_radius_of_gyration_m: 0.078
        shoulder_torque_nm: 56.9
        hand_radius_of_gyration_m: 0.054
