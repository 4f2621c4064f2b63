name: crowd_crossing
description: "Two files of three robots crossing at right angles through the same square; each is an obstacle to the others"
agents:
  - {name: east0, start: [-4.0, -1.2, 0.0], goal: [4.0, -1.2], sensors: {scan: {}, proximity: {}}}
  - {name: east1, start: [-4.5, 0.0, 0.0], goal: [3.5, 0.0], sensors: {scan: {}, proximity: {}}}
  - {name: east2, start: [-4.0, 1.2, 0.0], goal: [4.0, 1.2], sensors: {scan: {}, proximity: {}}}
  - {name: north0, start: [-1.2, -4.0, 1.5707963], goal: [-1.2, 4.0], sensors: {scan: {}, proximity: {}}}
  - {name: north1, start: [0.0, -4.5, 1.5707963], goal: [0.0, 3.5], sensors: {scan: {}, proximity: {}}}
  - {name: north2, start: [1.2, -4.0, 1.5707963], goal: [1.2, 4.0], sensors: {scan: {}, proximity: {}}}
controller: {name: potential_field, params: {}}
sim: {dt: 0.05, t_max: 60}
