name: swap
description: "Four robots on a circle trading places through its centre; each is an obstacle to the others"
agents:
  - {name: east, start: [3.0, 0.0, 3.14159265], goal: [-3.0, 0.0], sensors: {scan: {}, proximity: {}}}
  - {name: north, start: [0.0, 3.0, -1.5707963], goal: [0.0, -3.0], sensors: {scan: {}, proximity: {}}}
  - {name: west, start: [-3.0, 0.0, 0.0], goal: [3.0, 0.0], sensors: {scan: {}, proximity: {}}}
  - {name: south, start: [0.0, -3.0, 1.5707963], goal: [0.0, 3.0], sensors: {scan: {}, proximity: {}}}
controller: {name: orca, params: {}}
sim: {dt: 0.05, t_max: 60}
