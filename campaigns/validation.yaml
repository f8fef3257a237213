# Held-out validation set (issue 17, item 4): scenarios NEVER used to tune or calibrate a
# controller (a calibration's training campaign must be a subset of the paper matrix, paper.yaml;
# no point here is a point of it). What differs from the paper matrix: speeds (110, 180, 230 km/h on
# the straight; 70, 80, 90, 110 km/h in bends), bend radii 75 and 150 m, LEFT as well as right
# bends, wet and snow roads, burst times (4.5, 7 and 10 s on the straight, 7 and 10 s in bends), deflation
# in 0.1 s (the blowouts of the literature, shared/reference/anchors.md) and 1 s besides the
# paper's 3 s, and mu_burst 0.1 / 0.15 (the paper: 0.8, 0.6, 0.4, 0.2, 0.05). Every burst wheel,
# controllers iesp, linear and none.
#
# Bend speeds: only speeds the car can take before the burst (campaign.py checks it:
# V^2 / R <= 90 % of the saloon's lateral limit, 0.805 g on mu 0.9, scaled by the road's mu):
#   dry (mu 0.9, limit 0.80 g, 90 %: 0.72 g): 75 m: 70, 80 km/h = 0.51, 0.67 g;
#     150 m: 90, 110 km/h = 0.42, 0.63 g;
#   wet (mu 0.6, limit 0.54 g, 90 %: 0.48 g): 150 m at 85 km/h = 0.38 g;
#   snow (mu 0.2, limit 0.18 g, 90 %: 0.16 g): 150 m at 50 km/h = 0.13 g.
# A bend's burst comes at least 1 s into its arc (checked too): the 0.8 R clothoid entry of the
# 150 m bend takes 8.6 s at 50 km/h, hence the snow case's burst at 10 s.
# The straight at 230 km/h: above the saloon's top speed (about 215 km/h), so it coasts down from
# 230 km/h to the burst as paper.yaml's 250 km/h straight does.
#
# The mixed product (snow only at low speeds, wet at moderate ones) is why this file uses
# `cases:` (a list of sub-products, each with the shared axes of `vary`): 192 scenarios.
name: validation
description: held-out validation set (other speeds, radii 75/150 m left and right, wet and snow, blowouts in 0.1 s)
base: ../scenarios/paper_bend100_rr_burst_iesp.yaml
vary:
  burst_wheel: [FL, FR, RL, RR]
  controller: [iesp, linear, none]
cases:
  # dry straight, other speeds, a later burst, blowouts (0.1 s) and 1 s deflations: 3 x 4 x 2 x 3 = 72
  - trajectory: [straight]
    speed_kmh: [110, 180, 230]
    mu_burst: [0.1]
    burst_time: [4.5]
    burst.deflation_duration: [0.1, 1.0]
  # dry bends of 75 and 150 m, right and left, burst at 7 s, 1 s deflation: 6 x 4 x 3 = 72
  - trajectory: [bend75, bend75_left, bend150, bend150_left]
    speed_kmh: {bend75: [70, 80], bend75_left: [80], bend150: [90, 110], bend150_left: [110]}
    mu_burst: [0.15]
    burst_time: [7.0]
    burst.deflation_duration: [1.0]
  # wet road (mu 0.6): straight at 130 km/h and the 150 m left bend at 85 km/h, burst at 7 s,
  # blowouts: 2 x 4 x 3 = 24
  - trajectory: [straight, bend150_left]
    speed_kmh: {straight: [130], bend150_left: [85]}
    mu_burst: [0.1]
    burst_time: [7.0]
    road.condition: [wet]
    road.mu: [0.6]
    burst.deflation_duration: [0.1]
  # snow (mu 0.2): straight at 70 km/h and the 150 m right bend at 50 km/h, burst at 10 s,
  # the paper's 3 s deflation and mu_burst 0.05: 2 x 4 x 3 = 24
  - trajectory: [straight, bend150]
    speed_kmh: {straight: [70], bend150: [50]}
    mu_burst: [0.05]
    burst_time: [10.0]
    road.condition: [snow]
    road.mu: [0.2]
