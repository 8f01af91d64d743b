# A SIMULATED "TRUE ROBOT" for trying the identification loop before going to the
# cell (docs/user_guide.md, "Identify your robot"): not an IRB 1600's data.
#
# It is models/irb1600_6_12.yaml with the dynamics a real unit differs by,
# chosen by hand and never shown to the identification's tests:
# masses 15-20 % off, centres of mass moved by 10-40 mm, the wrist's own links
# of real weight (link 3 without them; links 5 and 6 with the inertia of their
# drive trains about their axes folded in, as a real joint feels its motor's
# rotor), friction on all six joints.
# `irb-drake excitation --true-robot models/simulated_true_robot.yaml` runs the
# designed excitation on it in the execution Diagram and logs what a
# controller would (4 ms, torque noise); `irb-drake identify-dynamics` on that
# log should give these numbers back.
name: simulated_true_robot
# What of this file is assumed, not data about an IRB 1600: every result made
# with it repeats these lines. A file written by `irb-drake identify-dynamics`
# lists what its logs could not determine instead.
assumed:
  - "a simulated robot for trying the identification, not data of any IRB 1600"
gravity_m_s2: 9.81

# docs/method.md §2.1, classic DH (3.1): A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i),
# theta_i = q_i + theta_offset_deg.  docs/method.md §2.2: joint range, datasheet speed and the
# torque bounds (5.1)-(5.2).  The wrist axes 4-6 have no torque data ("--" in the source
# 2.2); their torque fields are null and their URDF effort is each link's effort_Nm.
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
    mass_g: 88734.4                  # 0.85 x
    com_mm: [71.98, -333.26, -1.92]
    inertia_unit: kg_mm2
    inertia:
      - [916143.5, 1648.5, 20576.0]
      - [1648.5, 859200.1, -11162.0]
      - [20576.0, -11162.0, 191596.5]
  - name: link_2
    mass_g: 24133.5                  # 1.18 x
    com_mm: [226.93, -10.15, -162.8]
    inertia_unit: g_mm2
    inertia:
      - [812755326.0, -2541035.5, -99074.3]
      - [-2541035.5, 62481132.9, -57346346.9]
      - [-99074.3, -57346346.9, 829569227.2]
  - name: link_3                      # without the wrist, which is links 4-6 here
    mass_g: 38120.0
    com_mm: [18.88, -4.72, 111.81]
    inertia_unit: kg_mm2
    inertia:
      - [214000.0, 0.0, 0.0]
      - [0.0, 262000.0, -0.1]
      - [0.0, -0.1, 76000.0]
  - name: link_4                      # the forearm tube with the wrist motors
    mass_g: 6200.0
    com_mm: [4.0, 330.0, 9.0]
    inertia_unit: kg_mm2
    inertia:
      - [190000.0, 0.0, 0.0]
      - [0.0, 15500.0, 0.0]
      - [0.0, 0.0, 190000.0]
    effort_Nm: 80.0
  - name: link_5
    mass_g: 2300.0
    com_mm: [0.0, 3.0, 14.0]
    inertia_unit: kg_mm2
    inertia:
      - [9000.0, 0.0, 0.0]
      - [0.0, 8000.0, 0.0]
      - [0.0, 0.0, 7500.0]
    effort_Nm: 60.0
  - name: link_6
    mass_g: 450.0
    com_mm: [0.0, 0.0, 52.0]
    inertia_unit: kg_mm2
    inertia:
      - [2400.0, 0.0, 0.0]
      - [0.0, 2400.0, 0.0]
      - [0.0, 0.0, 3600.0]
    effort_Nm: 30.0

wrist_placeholders: []             # the wrist's own links are above

# docs/method.md §2.4, per-joint static friction for joints 1-3:
#   tau_f = (Fc + (Fs - Fc) exp(-(q_dot/ws)^2)) sign(q_dot) + Fv q_dot
# Friction on all six joints: the shipped file's joints 1-3 moved by 10-30 %, and a wrist.
friction:
  joints:
    - {Fs_Nm: 30.5, Fc_Nm: 20.1, Fv_Nm_s_rad: 14.2, ws_rad_s: 0.0085}
    - {Fs_Nm: 47.0, Fc_Nm: 37.4, Fv_Nm_s_rad: 6.9, ws_rad_s: 0.0031}
    - {Fs_Nm: 27.8, Fc_Nm: 19.5, Fv_Nm_s_rad: 10.8, ws_rad_s: 0.0094}
    - {Fs_Nm: 5.2, Fc_Nm: 3.6, Fv_Nm_s_rad: 1.9, ws_rad_s: 0.02}
    - {Fs_Nm: 4.1, Fc_Nm: 2.8, Fv_Nm_s_rad: 1.4, ws_rad_s: 0.02}
    - {Fs_Nm: 2.0, Fc_Nm: 1.3, Fv_Nm_s_rad: 0.6, ws_rad_s: 0.02}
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
payload:                        # the true glue gun: 1.8 kg, not the tool file's 1.5
  mass_kg: 1.8
  com_mm: [0.0, 6.0, 72.0]       # from the flange, in the flange frame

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
