name: mitjans_multi
description: "Several rectangles in the way (Mitjans 2014's multi-obstacle runs, fig. 2.3)"
world:
  margin: 0.1
  obstacles:
    - rectangle: {center: [-1.5, -0.3], size: [0.8, 1.4]}
    - rectangle: {center: [0.8, 1.4], size: [0.8, 1.4]}
    - rectangle: {center: [2.4, -0.3], size: [0.6, 1.2]}
agents:
  - start: [-4.0, 0.0, 0.0]
    goal: [4.0, 0.5]
    radius: 0.15
    sensors:
      scan: {n_beams: 72, max_range: 1.5}
      proximity: {}
sim: {dt: 0.05, t_max: 80}
