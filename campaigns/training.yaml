# The calibration TRAINING set of issue 17 (iesp-calibrate: campaigns/calibration/*.yaml): a
# subset of the paper matrix (paper.yaml) weighted to its hard cases, measured in the kept paper
# campaign (campaigns/results/paper):
# - rear bursts on the 250 km/h straight (every RL / RR one spins with the IESP) and the outer
#   (left) rear bursts on the 100 m right bend at 95 km/h (RL mu 0.05 .. 0.6 spin with the IESP);
# - front bursts where no control exceeds 1 m: the 100 m bend at 95 km/h (FL mu 0.2 / 0.05: 36 /
#   103 m), the 50 m bend at 65 km/h (FL mu 0.2 / 0.05: 13 / 51 m), the 250 km/h straight (FR
#   mu 0.2 / 0.05: 4.9 / 5.0 m), and the case where the IESP is far worse than no control
#   (bend100_95kmh_fl_mu0.6: 2.78 m against 0.29 m);
# - the inner wheels of the same runs (FR, RR on the right bends), where the controller must not
#   make things worse;
# - three mu_burst values (0.6, 0.2, 0.05) of the paper's five;
# - fast deflations (added 2026-12-25, issue 17): the same three trajectories at mu_burst 0.2 with
#   the literature's 0.1 s blowout and a 1 s deflation (shared/reference/anchors.md), every wheel.
#   The paper's 3 s deflation alone let the calibration drift the parameters that matter only in
#   the fault mode (estimator.fault_c_scale to 0.95, which left the slip-angle estimate 30 % low
#   after a fast rear burst: campaigns/results/calibration/README.md); these points are on the
#   paper matrix's own roads and speeds, none of them a validation point (other radii, speeds, roads).
# 3 trajectories x 4 wheels x (3 mu + 2 fast deflations) = 60 scenarios. The no-burst bend (must
# stay passive) and the FMVSS 126 sine with dwell (must pass) are the calibration files'
# constraints, not training scenarios. The controller axis is replaced by the calibrated
# controller (and none for the reference runs).
# NEVER add a validation scenario here (issue 17 item 4: the validation campaign is held out).
name: training
description: calibration training set (issue 17), hard cases of the paper matrix and fast deflations on its roads
base: ../scenarios/paper_bend100_rr_burst_iesp.yaml
vary:
  burst_wheel: [FL, FR, RL, RR]
  controller: [iesp]
cases:
  # the paper's 3 s deflation: 3 x 4 x 3 = 36
  - trajectory: [straight, bend100, bend50]
    speed_kmh: {straight: [250], bend100: [95], bend50: [65]}
    mu_burst: [0.6, 0.2, 0.05]
  # blowouts in 0.1 s and deflations in 1 s: 3 x 4 x 2 = 24
  - trajectory: [straight, bend100, bend50]
    speed_kmh: {straight: [250], bend100: [95], bend50: [65]}
    mu_burst: [0.2]
    burst.deflation_duration: [0.1, 1.0]
