name: crowd_crossing
description: "Two files of three robots crossing at right angles through one square; each is an obstacle to the others"
controller: {name: orca, params: {}}
agents:
  - {name: east_1, start: [-4.0, -1.2, 0.0], goal: [4.0, -1.2], sensors: {scan: {}, proximity: {}}}
  - {name: east_2, start: [-4.0, 0.0, 0.0], goal: [4.0, 0.0], sensors: {scan: {}, proximity: {}}}
  - {name: east_3, start: [-4.0, 1.2, 0.0], goal: [4.0, 1.2], sensors: {scan: {}, proximity: {}}}
  - {name: north_1, start: [-1.2, -4.0, 1.5707963], goal: [-1.2, 4.0], sensors: {scan: {}, proximity: {}}}
  - {name: north_2, start: [0.0, -4.0, 1.5707963], goal: [0.0, 4.0], sensors: {scan: {}, proximity: {}}}
  - {name: north_3, start: [1.2, -4.0, 1.5707963], goal: [1.2, 4.0], sensors: {scan: {}, proximity: {}}}
sim: {dt: 0.05, t_max: 60}
