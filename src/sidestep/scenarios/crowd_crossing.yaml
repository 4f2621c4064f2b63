name: crowd_crossing
description: "Two groups of four robots crossing at right angles through one square; each is an obstacle to the others"
agents:
  - {name: east_1, start: [-3.5, -1.2, 0.0], goal: [3.5, -1.2], sensors: {scan: {}, proximity: {}}}
  - {name: east_2, start: [-3.5, -0.4, 0.0], goal: [3.5, -0.4], sensors: {scan: {}, proximity: {}}}
  - {name: east_3, start: [-3.5, 0.4, 0.0], goal: [3.5, 0.4], sensors: {scan: {}, proximity: {}}}
  - {name: east_4, start: [-3.5, 1.2, 0.0], goal: [3.5, 1.2], sensors: {scan: {}, proximity: {}}}
  - {name: north_1, start: [-1.2, -3.5, 1.5707963], goal: [-1.2, 3.5], sensors: {scan: {}, proximity: {}}}
  - {name: north_2, start: [-0.4, -3.5, 1.5707963], goal: [-0.4, 3.5], sensors: {scan: {}, proximity: {}}}
  - {name: north_3, start: [0.4, -3.5, 1.5707963], goal: [0.4, 3.5], sensors: {scan: {}, proximity: {}}}
  - {name: north_4, start: [1.2, -3.5, 1.5707963], goal: [1.2, 3.5], sensors: {scan: {}, proximity: {}}}
controller: {name: orca, params: {}}
sim: {dt: 0.05, t_max: 60}
