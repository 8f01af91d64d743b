# ABB IRB 1600-6/1.2 -- robot data (docs/method.md §2.1-2.4).
#
# Every number is kept in the unit the source gives it in; the unit is part of
# each field's name. irb_drake/formats/robot_file.py converts to SI once, on loading.
# Regenerate the URDFs after any change: python scripts/make_urdf.py

name: irb1600_6_12
# What of this file is assumed, not data about an IRB 1600: every result made
# with it repeats these lines. A file written by `irb-drake identify-dynamics`
# lists what its logs could not determine instead.
assumed:
  - "friction of joints 1-3: a published identification of an IRB 2400, not of this robot"
  - "wrist links 4-6: 0.1 kg placeholders without friction (link 3 holds the wrist's mass)"
gravity_m_s2: 9.81

# docs/method.md §2.1, classic DH (3.1): A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i),
# theta_i = q_i + theta_offset_deg.  docs/method.md §2.2: joint range, datasheet speed and the
# torque bounds (5.1)-(5.2).  The wrist axes 4-6 have no torque data ("--" in the source
# 2.2); their torque fields are null and their URDF effort comes from wrist_placeholders
# (a file may give the bounds of all three; the six-axis planner then holds the wrist to them).
joints:
  - {name: joint_1, theta_offset_deg: 0.0, d_mm: 486.5, a_mm: 150.0, alpha_deg: -90.0,
     lower_deg: -180.0, upper_deg: 180.0, max_speed_deg_s: 150.0,
     torque_max_Nm: 533.2552, torque_min_Nm: -526.0914}
  - {name: joint_2, theta_offset_deg: -90.0, d_mm: 0.0, a_mm: 475.0, alpha_deg: 0.0,
     lower_deg: -63.0, upper_deg: 136.0, max_speed_deg_s: 160.0,
     torque_max_Nm: 1128.6251, torque_min_Nm: -1112.8514}
  - {name: joint_3, theta_offset_deg: 0.0, d_mm: 0.0, a_mm: 0.0, alpha_deg: -90.0,
     lower_deg: -235.0, upper_deg: 55.0, max_speed_deg_s: 170.0,
     torque_max_Nm: 287.2087, torque_min_Nm: -297.8804}
  - {name: joint_4, theta_offset_deg: 0.0, d_mm: 600.0, a_mm: 0.0, alpha_deg: 90.0,
     lower_deg: -200.0, upper_deg: 200.0, max_speed_deg_s: 320.0,
     torque_max_Nm: null, torque_min_Nm: null}
  - {name: joint_5, theta_offset_deg: 180.0, d_mm: 0.0, a_mm: 0.0, alpha_deg: 90.0,
     lower_deg: -115.0, upper_deg: 115.0, max_speed_deg_s: 400.0,
     torque_max_Nm: null, torque_min_Nm: null}
  - {name: joint_6, theta_offset_deg: 0.0, d_mm: 65.0, a_mm: 0.0, alpha_deg: 0.0,
     lower_deg: -400.0, upper_deg: 400.0, max_speed_deg_s: 480.0,
     torque_max_Nm: null, torque_min_Nm: null}

# docs/method.md §2.2: the planner's own, stricter limits for the three positioning joints.
planning_limits:
  speed_cap_rad_s: 1.0                      # friction was identified only up to here
  accel_bound_rad_s2: [0.25, 0.10, 0.25]    # smoothing bounds (5.7)-(5.9)

# docs/method.md §2.3, Table 3.4 and (3.54)-(3.56): links 1-3 with the wrist locked at q4..q6 = 0
# (the wrist's mass is contained in link 3).
# READING ADOPTED (docs/method.md §2.3; the source does not state it):
#   com_mm       vector FROM JOINT i (the origin of DH frame i-1) to the c.o.m.,
#                expressed in the axes of DH frame i;
#   inertia      about the c.o.m., in the axes of DH frame i, in the unit of
#                inertia_unit: I1 and I3 in kg mm^2, I2 in g mm^2.
links:
  - name: link_1
    mass_g: 104393.43
    com_mm: [51.98, -343.26, -11.92]
    inertia_unit: kg_mm2
    inertia:
      - [1077815.9, 1939.4, 24207.0]
      - [1939.4, 1010823.7, -13131.7]
      - [24207.0, -13131.7, 225407.6]
  - name: link_2
    mass_g: 20452.12
    com_mm: [201.93, -0.15, -182.8]
    inertia_unit: g_mm2
    inertia:
      - [688775700.03, -2153419.93, -83961.29]
      - [-2153419.93, 52950112.68, -48598599.09]
      - [-83961.29, -48598599.09, 703024768.84]
  - name: link_3
    mass_g: 50588.7
    com_mm: [-11.12, 15.28, 96.81]
    inertia_unit: kg_mm2
    inertia:
      - [249444.6, 0.0, 0.0]
      - [0.0, 305986.7, -0.1]
      - [0.0, -0.1, 88391.5]

# PLACEHOLDERS, not data: links 4-6 of the 6-joint arm are not in the source.
# Small solid bodies (100 g, 1e-5 kg m^2 = 10 kg mm^2 about each axis) centred on
# each DH frame's origin, read the same way as the links above, so that the
# 6-joint model is physically valid and its dynamics stay close to the planning
# model's.  The effort is the URDF actuator limit only.  A file with the wrist's
# own data (an identification) gives six `links` instead and no placeholders;
# the three-joint model then carries links 4-6 on link 3, locked at q4..q6 = 0.
wrist_placeholders:
  - name: link_4
    mass_g: 100.0
    com_mm: [0.0, 0.0, 0.0]
    inertia_unit: kg_mm2
    inertia: [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]
    effort_Nm: 50.0
  - name: link_5
    mass_g: 100.0
    com_mm: [0.0, 0.0, 0.0]
    inertia_unit: kg_mm2
    inertia: [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]
    effort_Nm: 50.0
  - name: link_6
    mass_g: 100.0
    com_mm: [0.0, 0.0, 0.0]
    inertia_unit: kg_mm2
    inertia: [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]
    effort_Nm: 50.0

# docs/method.md §2.4, per-joint static friction for joints 1-3:
#   tau_f = (Fc + (Fs - Fc) exp(-(q_dot/ws)^2)) sign(q_dot) + Fv q_dot
# ASSUMPTIONS: values of a published identification of an ABB IRB 2400, of the same
# class; replace them with an identification of your own robot.
friction:
  joints:
    - {Fs_Nm: 36.3, Fc_Nm: 24.2, Fv_Nm_s_rad: 11.85, ws_rad_s: 0.0085}
    - {Fs_Nm: 39.2, Fc_Nm: 31.2, Fv_Nm_s_rad: 8.32, ws_rad_s: 0.0031}
    - {Fs_Nm: 25.3, Fc_Nm: 16.9, Fv_Nm_s_rad: 9.36, ws_rad_s: 0.0094}
  # sign(q_dot) -> tanh(q_dot / smoothing_rad_s) wherever a derivative is needed.
  smoothing_rad_s: 0.001
  # Low-velocity penalty (thesis 5.1.2), optimisation only: an extra friction torque
  # torque_Nm * (1 - (q_dot/speed_rad_s)^2)^2 * sign(q_dot) for |q_dot| < speed_rad_s,
  # which makes slow joint motion expensive.  CHOICE of this project: the thesis
  # shows its "updated" model only as a plot; the shape and size here are ours.
  # Size: 30 % of Fc. Measured on circle_r15 (4 starts): the penalised optimum then
  # costs 52.21 J true energy against 52.19 J for the unpenalised one; with the
  # full Fc the penalty dominated and the plan cost 52.41 J.
  low_velocity_penalty:
    speed_rad_s: 0.1
    torque_Nm: [7.26, 9.36, 5.07]

# Payload at the TCP (flange), docs/method.md §2.3: configuration, default none.
payload:
  mass_kg: 0.0
  com_mm: [0.0, 0.0, 0.0]       # from the flange, in the flange frame

# The cell: the robot stands on a plinth (docs/method.md §3.4), drawn in the URDF as a visual.
plinth:
  height_mm: 500.0
  width_mm: 600.0                # square footprint, centred on joint 1
  front_clearance_mm: 300.0      # below z = 0 the TCP must be at x >= this (4.32)-(4.33)

# Collision geometry (not in the method; its limits (4.28)-(4.33) let a path run
# through the base): the real arm's extent, as axis-aligned bounding boxes of the
# ROS-Industrial abb_irb1600_support collision meshes of the IRB 1600-6/1.2, each
# in its link frame of that description. Those frames sit, at q = 0 and unrotated,
# at link_origins_mm (base_link, link_1 .. link_6). CHOICE: the boxes themselves are
# the collision primitives; they over-approximate the real shapes, so a clearance
# they keep the real arm keeps too. In the 3-joint planning model links 4-6 ride on
# link 3 (joints 4-6 at 0). The plinth (above) is a box under base_link; the floor a
# half-space at its foot; the tool a sphere at the TCP whose radius each task gives.
collision:
  link_origins_mm: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [150.0, 0.0, 486.5],
                    [150.0, 0.0, 961.5], [450.0, 0.0, 961.5], [750.0, 0.0, 961.5],
                    [815.0, 0.0, 961.5]]
  boxes:
    - {link: base_link, min_mm: [-382.0, -242.0, 0.0], max_mm: [278.0, 242.0, 171.0]}
    - {link: link_1, min_mm: [-264.0, -163.0, 125.0], max_mm: [315.0, 193.0, 651.0]}
    - {link: link_2, min_mm: [-120.0, -252.0, -88.0], max_mm: [103.0, -107.0, 545.0]}
    - {link: link_3, min_mm: [-175.0, -120.0, -136.0], max_mm: [314.0, 161.0, 108.0]}
    - {link: link_4, min_mm: [14.0, -63.0, -56.0], max_mm: [355.0, 62.0, 56.0]}
    - {link: link_5, min_mm: [-42.0, -23.0, -42.0], max_mm: [42.0, 24.0, 42.0]}
    - {link: link_6, min_mm: [-65.0, -25.0, -25.0], max_mm: [0.0, 25.0, 25.0]}

# Visual geometry only (cylinders drawn along each link); no effect on dynamics.
visual:
  link_radius_mm: [110.0, 70.0, 60.0, 45.0, 40.0, 35.0]
