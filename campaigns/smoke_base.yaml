# Base of campaigns/smoke.yaml: the paper's example shortened to 4 s, the burst at 1 s.
name: smoke
description: 100 m right bend, 95 km/h, RR burst at 1 s, 4 s
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: clothoid, length: 80.0, curvature_start: 0.0, curvature_end: -0.01}
    - {kind: arc, length: 560.0, radius: -100.0}
initial_speed: 26.3889
pedals:
  speed_holder: {speed: 26.3889, until: 1.0, after: hold}
burst: {wheel: RR, time: 1.0, deflation_duration: 1.0, mu_long_burst: 0.05, mu_trasv_burst: 0.05}
controller: iesp
end: {duration: 4.0}
