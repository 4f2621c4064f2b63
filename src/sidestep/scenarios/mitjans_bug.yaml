name: mitjans_bug
description: "Mitjans 2014's Bug run: start (-3, 0) heading -20 deg, goal (3, 1), sonar range 1.5, a rectangle across the line"
world:
  margin: 0.1
  obstacles:
    - rectangle: {center: [0.0, 0.0], size: [1.0, 1.6]}
agents:
  - start: [-3.0, 0.0, -0.3490658503988659]
    goal: [3.0, 1.0]
    radius: 0.15
    sensors:
      scan: {n_beams: 72, max_range: 1.5}
      proximity: {}
sim: {dt: 0.05, t_max: 60}
