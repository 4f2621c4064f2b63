name: goal_enclosed
description: "The goal inside a closed square ring of four walls: no path exists; a complete method must say so"
world:
  margin: 0.1
  obstacles:
    - rectangle: {center: [2.5, 0.85], size: [2.0, 0.3]}
    - rectangle: {center: [2.5, -0.85], size: [2.0, 0.3]}
    - rectangle: {center: [1.65, 0.0], size: [0.3, 1.4]}
    - rectangle: {center: [3.35, 0.0], size: [0.3, 1.4]}
agents:
  - start: [-2.0, 0.0, 0.0]
    goal: [2.5, 0.0]
    radius: 0.15
    sensors:
      scan: {n_beams: 72, max_range: 1.5}
      proximity: {}
sim: {dt: 0.05, t_max: 90}
