# A Clearpath Jackal as a differential drive on MuJoCo's physics (sidestep.sim.mujoco_plant; the
# mujoco extra): the command reaches the wheels at once (no latency, the exact pose, free
# compute, as in the ideal loop), and the wheels' motors, mass, friction and contacts decide the
# motion. Each figure names its source; "assumed" marks a figure no specification gives.
name: mujoco
engine: mujoco
# The Jackal's published weight, 17 kg (Clearpath's Jackal spec sheet); jackal_description's
# base_link alone is 16.523 kg. The model's two wheels take 0.477 kg each (assumed) of it.
mass: 17.0
# jackal_description, urdf/jackal.urdf.xacro: wheel_radius 0.098, track 0.37559 (0.37 m
# rounded); base_link's inertia (16.523 kg: ixx 0.3136, iyy 0.3922, izz 0.4485 kg·m²)
# scaled to the chassis mass is in sim/mujoco_model.py.
wheel_radius: 0.098
track: 0.37559
# assumed: rubber tyres on a hard indoor floor.
friction: 1.0
# MuJoCo's default timestep (its documentation, <option timestep>: 0.002 s).
timestep: 0.002
# assumed: a wheel-velocity loop that holds its speed under load (k_v = 5 N·m·s/rad: half the
# robot's mass reflected to a wheel, (m/2) r² ≈ 0.08 kg·m², follows in τ ≈ 16 ms); a step of the
# command is then limited by the tyres' grip, about μ g ≈ 9.8 m/s², and the wheels slip.
motor_gain: 5.0
