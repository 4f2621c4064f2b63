# dwa's critic weights and headway only, around the defaults (horizon, margins and cap fixed)
alpha: {low: 0.1, high: 2.0, log: true}
beta: {low: 0.2, high: 5.0, log: true}
gamma: {low: 0.1, high: 2.0, log: true}
headway: [0.0, 1.0]
