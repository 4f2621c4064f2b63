name: u_trap_deep
description: "A concave U deeper than u_trap's (arms 3.0 m long, 2.4 m apart) opening toward the robot, the goal behind it"
world:
  margin: 0.1
  obstacles:
    - polygon:
        vertices: [[-1.8, 1.5], [-1.8, 1.2], [1.2, 1.2], [1.2, -1.2], [-1.8, -1.2], [-1.8, -1.5], [1.5, -1.5], [1.5, 1.5]]
agents:
  - start: [-4.0, 0.0, 0.0]
    goal: [3.5, 0.0]
    radius: 0.15
    sensors:
      scan: {n_beams: 72, max_range: 1.5}
      proximity: {}
sim: {dt: 0.05, t_max: 90, stuck_window: 15}
