-- Simulated user B of the paper (Kucuktabak et al., ICORR 2023: "Virtual Physical Coupling of Two
-- Lower-Limb Exoskeletons"): the user with the smaller hip and knee range of motion and the
-- shorter, quicker steps. Chosen from the paper's description of the uncoupled trial only (peak
-- differences to A of about 20 deg at the hip, ~80 % of the cycle, and at the knee, ~0 %), never
-- fitted to the coupled trials.
-- Keys are the fields of exodyad::sim::UserProfile (src/sim/user_profile.hpp), SI units.
-- The script layer loads this table; tests/sim check that its keys and values match the C++
-- defaults (paper_user_b()).
return {
  name = "B",
  -- Body: not reported in the paper; a typical adult man (uncertain).
  height = 1.75,                -- m; somewhat smaller (uncertain)
  mass = 70.0,                  -- kg (uncertain)
  -- Gait pattern: Winter's normal-speed hip and knee angles (Winter 2009), scaled and shifted.
  stride_time = 2.0,            -- s; roughly 1.8..2.6 s at 0.8 km/h, B the quicker steps
  stance_fraction = 0.68,       -- of the cycle; roughly 68..75 %, the quicker steps shorter
  stride_time_cv = 0.02,        -- 1; healthy adults 1..3 % (Hausdorff et al. 1996)
  hip_rom_scale = 0.6,          -- 1: the smaller hip range (24 deg)
  knee_rom_scale = 0.6,         -- 1: the smaller knee range (34 deg)
  hip_offset = -0.17453292519943295,  -- rad (-10 deg): peak flexion about 17 deg below A's
  knee_offset = 0.20943951023931953,  -- rad (12 deg): lands on a knee 20 deg more flexed than A
  trunk_lean = 0.0,             -- rad, backpack pitch kept (forward positive)
  -- Joint impedance toward the pattern (docs/hardware.md, Human reference data).
  hip_stiffness_swing = 50.0,   -- Nm/rad; 34..66
  hip_damping_swing = 3.25,     -- Nm s/rad; 1.9..4.6
  hip_stiffness_stance = 50.0,  -- Nm/rad; not published, the swing value (assumption)
  hip_damping_stance = 3.25,    -- Nm s/rad; as in swing (assumption)
  knee_stiffness_swing = 2.0,   -- Nm/rad; 0..3.5
  knee_damping_swing = 0.5,     -- Nm s/rad (assumption)
  knee_stiffness_stance = 200.0,  -- Nm/rad; stance quasi-stiffness 140..290
  knee_damping_stance = 5.0,    -- Nm s/rad (assumption)
  -- Trunk balance on the backpack pitch (modelling assumption; quiet-stance PD, Peterka 2002).
  balance_stiffness = 600.0,    -- Nm/rad
  balance_damping = 200.0,      -- Nm s/rad
  balance_torque_max = 1500.0,  -- Nm; only bounds the reaction to a push (a fall beyond it)
  -- Stance ankle (ankle quasi-stiffness about 5 Nm/rad/kg, Shamaei et al. 2013).
  ankle_stiffness = 400.0,      -- Nm/rad
  ankle_damping = 150.0,        -- Nm s/rad (assumption)
  -- Gait phase response to the felt torque (Righetti et al. 2006; Ahn and Hogan 2012):
  -- 1 / (0.4 s x 50 Nm/rad), re-timing within about one swing (uncertain).
  phase_sensitivity = 0.05,     -- rad/(N m s)
  felt_torque_cutoff = 2.0,     -- Hz
  -- Motor noise and internal model.
  motor_noise = 1.0,            -- Nm, std (uncertain)
  motor_noise_time = 0.1,       -- s, correlation time
  feedforward_scale = 1.0,      -- 1, exact internal model of the own body
  -- Locomotor adaptation (Emken et al. 2007), off: its rate when coupled is unknown.
  adaptation_rate = 0.0,        -- 1 per stride
  adaptation_retention = 0.95,  -- 1 per stride
}
