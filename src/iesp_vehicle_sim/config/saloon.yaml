# Mid-size front-wheel-drive saloon (D segment, about 1500 kg), the plant of the IESP simulations.
# SI units; angles in degrees where the key ends in _deg. Every number carries its source.
# References:
#   [A]  Allen et al., DOT HS 807 956 (1992), as tabulated in the CommonRoad vehicle models
#        (shared/reference/anchors.md): BMW 320i (car 2) is the saloon we scale from.
#   [VW] VW Passat B6 saloon (2005-2010) manufacturer data: wheelbase 2.709 m, track 1.552/1.551 m,
#        2.0 TDI 103 kW / 320 N m, kerb mass about 1450-1550 kg, Cd 0.28-0.31.
#   [G]  Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992.
#   [P]  Pacejka, Tire and Vehicle Dynamics, 3rd ed., 2012.
#   [K]  Kiencke & Nielsen, Automotive Control Systems, 2nd ed., 2005: Burckhardt's tyre-road
#        friction curves mu(sigma) = c1 (1 - exp(-c2 sigma)) - c3 sigma per road surface.
#   [PAC] PAC2002 tyre set used by CommonRoad (anchors.md): lateral peak 1.05 at about 8.5 deg,
#        pCy1 = 1.3507 -> sliding/peak = sin(pCy1 pi/2) = 0.85.
#   [Pang] Pang, Bei, Li, Yin (via anchors.md): deflated tyre rolling resistance about x30.
name: saloon

body:
  mass: 1500.0              # kg; mid-size saloon, [VW] kerb 1450-1550 kg + driver (issue asks 1400-1600)
  wheelbase: 2.709          # m; [VW]
  lf: 1.084                 # m; GC to front axle: 60 % of the weight on the front axle, typical FWD [G] p.4; 0.40 * 2.709
  lr: 1.625                 # m; GC to rear axle: 2.709 - 1.084
  cg_height: 0.55           # m; [A] Escort 0.558, BMW 320i 0.575
  track_front: 1.552        # m; [VW]
  track_rear: 1.551         # m; [VW]
  # Inertias: radii of gyration of [A] BMW 320i (kx = sqrt(207/966) = 0.463 m, ky = sqrt(1566/966) = 1.273 m,
  # kz = sqrt(1792/1093) = 1.280 m) scaled with track (x) and wheelbase (y, z), times 1500 kg.
  inertia_roll: 410.0       # kg m^2; 1500 * (0.463 * 1.552/1.3755)^2
  inertia_pitch: 2680.0     # kg m^2; 1500 * (1.273 * 2.709/2.579)^2
  inertia_yaw: 2710.0       # kg m^2; 1500 * (1.280 * 2.709/2.579)^2 (check: m lf lr = 2642, [G] Iz ~ m a b)
  drag_area: 0.64           # m^2; Cd A = 0.29 * 2.2 m^2 [VW]
  air_density: 1.225        # kg/m^3; ISA sea level
  # Body outline (the ISO 3888 lane changes' cone check, b = width): [VW] saloon 2009-2010 length
  # 4.765 m, width 1.820 m without mirrors (the b of ISO 3888, which counts the body, not the mirrors).
  width: 1.820              # m; [VW]
  length: 4.765             # m; [VW]
  # Front overhang (front bumper ahead of the front axle): engineering estimate, 45 % of the
  # 2.056 m of overhangs (4.765 - 2.709), a transverse-engine FWD saloon's short nose; rear 1.131 m.
  front_overhang: 0.925     # m

suspension:
  # Wheel rates chosen to keep the [A] BMW 320i ride frequency (24.4 kN/m on a 301 kg front corner and
  # 19.6 kN/m on a 245 kg rear corner: omega^2 = 80.5 s^-2, 1.43 Hz) on this car's corners
  # (front 1500*1.625/2.709/2 = 450 kg, rear 300 kg).
  spring_front: 36200.0     # N/m; 80.5 * 450
  spring_rear: 24200.0      # N/m; 80.5 * 300
  damper_front: 2400.0      # N s/m; damping ratio 0.3 of the corner ([G] ch. 5: 0.2-0.4): 2*0.3*sqrt(36200*450)
  damper_rear: 1600.0       # N s/m; 2*0.3*sqrt(24200*300)
  # Anti-roll bars as a wheel rate per unit left/right travel difference (force on each wheel =
  # k_arb (s_this - s_other)). Chosen for a roll gradient of about 5 deg/g with 63 % of the roll
  # stiffness in front, within [G] ch. 8 (3-7 deg/g) and typical FWD practice.
  antiroll_front: 15000.0   # N/m
  antiroll_rear: 5000.0     # N/m
  tyre_vertical_stiffness: 200000.0  # N/m; passenger tyre 150-250 kN/m ([G] ch. 5; [P] ch. 9)

wheel:
  radius: 0.31              # m; 205/55 R16: unloaded 0.203 + 0.55*0.205 = 0.316 m, rolling radius about 0.31 m
  spin_inertia: 1.1         # kg m^2; [A] 1.7 kg m^2 at r = 0.344 m, scaled by (0.31/0.344)^4 (mass ~ r^2, gyration ~ r)
  rolling_resistance: 0.012 # -; passenger tyres on asphalt 0.010-0.015 [G] ch. 4
  tyre_width: 0.205         # m; section width of the 205/55 R16 above (ETRTO size code). Width over the tyres
                            # 1.552 + 0.205 = 1.757 m: the car's edge in the road-departure metric

tyre:
  # Cornering stiffness load sensitivity, p_Ky2 of [P] eq. 4.E25 (K_y ~ sin(2 atan(Fz/(p_Ky2 Fz0)))):
  # 1.715 is the 205/60R15 example tyre of [P] (appendix 3). Gives the car its understeer.
  lateral_stiffness_load_sensitivity: 1.715
  nominal_load: 3680.0      # N; Fz0 = m g / 4
  # Low-speed slip regularisation speed v_N (Rill, Road Vehicle Dynamics, 2011, sec. 3.4): below it the
  # tyre force is viscous. Stability of the explicit body step needs dt * K * g / v_N < 0.5 (checked).
  low_speed_velocity: 1.0   # m/s
  # Same regularisation for the deflated tyre's Coulomb friction (eq. 2): sliding speed below which it is viscous.
  # Its force gradient is only mu_burst*N/v, so it can be much lower (checked: dt * mu * g / v < 0.5).
  deflated_sliding_velocity: 0.1  # m/s
  # Undamaged tyre, per road condition (paper Figures 2-3). A scenario may rescale both peaks to its
  # road mu (0.9 in the paper's tests) keeping the shapes.
  # Longitudinal: [K] Burckhardt curves: dry c = (1.2801, 23.99, 0.52), wet (0.857, 33.822, 0.347),
  # snow (0.1946, 94.129, 0.0646), ice (0.05, 306.39, 0): sigma_p = ln(c1 c2/c3)/c2, peak, and mu(1).
  # Lateral: dry from [PAC]; wet/snow/ice: peak = longitudinal peak * 1.05/1.17 (the [PAC] lateral/longitudinal
  # ratio), alpha_p scaled from 8.5 deg by the Burckhardt sigma_p ratio to dry, sliding = 0.85 peak as [PAC]
  # (engineering estimates: the paper's Figures 2-3 are not reproduced in its text).
  roads:
    dry:
      mu_peak_long: 1.17
      sigma_peak: 0.17
      mu_slide_long: 0.76
      mu_peak_trasv: 1.05
      alpha_peak_deg: 8.5
      mu_slide_trasv: 0.89
    wet:
      mu_peak_long: 0.80
      sigma_peak: 0.131
      mu_slide_long: 0.51
      mu_peak_trasv: 0.72
      alpha_peak_deg: 6.5
      mu_slide_trasv: 0.61
    snow:
      mu_peak_long: 0.19
      sigma_peak: 0.06
      mu_slide_long: 0.13
      mu_peak_trasv: 0.17
      alpha_peak_deg: 3.0
      mu_slide_trasv: 0.145
    ice:
      mu_peak_long: 0.05
      sigma_peak: 0.03      # Burckhardt ice has c3 = 0 (no peak); mu reaches 99.99 % of c1 at sigma = 0.03
      mu_slide_long: 0.048  # assumed 4 % drop so the curve has a peak
      mu_peak_trasv: 0.045
      alpha_peak_deg: 1.5
      mu_slide_trasv: 0.038
  # Coefficients of the optional inflated-tyre model 'pacejka' (scenario car.tyre_model: pacejka;
  # tyre.PacejkaTyre: Magic Formula MF 5.2 / PAC2002 with combined slip, Pacejka 2012 sec. 4.3.2).
  # Source: [PAC], the PAC2002 set ("tire parameters from ADAMS handbook") of the CommonRoad vehicle
  # models (https://gitlab.lrz.de/tum-cps/commonroad-vehicle-models, PYTHON/vehiclemodels
  # parameters_vehicle*.py, p.tire.*; formulas in vehiclemodels/utils/tireModel.py), values copied
  # unchanged. Dimensionless; per unit load (Kx/Fz, Ky/Fz in 1/unit slip, 1/rad). Peaks: mu_x 1.1739
  # at sigma about 0.15, mu_y 1.0489 at about 8.7 deg; cornering stiffness 21.9 Fz per rad. A
  # scenario's road mu rescales both peaks (D), keeping B, C, E. Left out (zero here): the shifts
  # p_hx1 0.0012297, p_vx1 -8.8098e-6, r_hx1 0.0050722, r_hy1 5.7448e-6, r_by3 -0.027856, the
  # kappa-induced side force r_vy1..r_vy6 and the camber terms (p_dx3, p_dy3, p_hy3, p_vy3): see tyre.py.
  pacejka:
    p_cx1: 1.6411           # shape factor Cfx for longitudinal force
    p_dx1: 1.1739           # longitudinal friction Mux at Fznom
    p_ex1: 0.46403          # longitudinal curvature Efx at Fznom
    p_kx1: 22.303           # longitudinal slip stiffness Kfx/Fz at Fznom
    p_cy1: 1.3507           # shape factor Cfy for lateral forces
    p_dy1: 1.0489           # lateral friction Muy
    p_ey1: -0.0074722       # lateral curvature Efy at Fznom
    p_ky1: -21.92           # maximum value of stiffness Kfy/Fznom (1/rad; < 0 in ISO 8855)
    r_bx1: 13.276           # slope factor for combined slip Fx reduction
    r_bx2: -13.778          # variation of slope Fx reduction with kappa
    r_cx1: 1.2568           # shape factor for combined slip Fx reduction
    r_ex1: 0.65225          # curvature factor of combined Fx
    r_by1: 7.1433           # slope factor for combined Fy reduction
    r_by2: 9.1916           # variation of slope Fy reduction with alpha
    r_cy1: 1.0719           # shape factor for combined Fy reduction
    r_ey1: -0.27572         # curvature factor of combined Fy

powertrain:
  driven_axle: FWD          # [VW] Passat B6 2.0 TDI
  max_engine_torque: 320.0  # N m; [VW] 2.0 TDI; the paper varies this
  max_power: 103000.0       # W; [VW] 2.0 TDI
  max_overall_ratio: 13.0   # -; first gear x final drive of a 6-speed manual (about 3.77 * 3.45), ideal gearbox above
  driveline_efficiency: 0.92  # -; manual transaxle [G] ch. 2 (0.90-0.95)
  awd_front_share: 0.5      # -; only used when driven_axle is AWD (open centre differential)

brakes:
  max_torque_front: 2500.0  # N m per wheel; > 1.0 g front lock torque (about 1500 N m); front share 0.68 as [A] (0.64-0.76)
  max_torque_rear: 1200.0   # N m per wheel
  time_constant: 0.02       # s; hydraulic first-order lag, engineering estimate (ABS cycles 2-15 Hz, anchors.md)
  max_rate_front: 30000.0   # N m/s; full front torque in about 0.08 s (engineering estimate)
  max_rate_rear: 15000.0    # N m/s

burst:
  # Loaded-radius loss of a fully deflated 205/55 R16: the rim rides on the folded sidewalls, loaded radius
  # about 0.26 m (rim radius 0.203 m + two sidewalls and tread, about 0.05 m) against 0.31 m: engineering
  # estimate from the tyre geometry (SAE 970954, Robinette et al., reports the drag and pull, not the radius).
  radius_drop: 0.05         # m
  rolling_resistance_factor: 30.0  # -; [Pang]: deflated rolling resistance about 30 x
  deflation_duration: 3.0   # s; the paper's complete deflation in 3 s (real blowouts can be < 0.1 s, anchors.md)

steering:
  # Overall steering ratio (steering-wheel angle / road-wheel angle): [G] (steering systems) gives 15-20:1 for
  # passenger cars (15:1 sporty, 20:1 heavy); 16.0 as the plant node's /vehicle/steering conversion
  # (config/plant.yaml steering_ratio). The steering robot's profiles are steering-wheel angles:
  # FMVSS 126 amplitudes of 270 deg are 16.9 deg at the road wheels with it.
  ratio: 16.0               # -
