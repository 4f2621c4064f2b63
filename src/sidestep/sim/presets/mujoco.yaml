# A Clearpath Jackal as a differential drive on MuJoCo's physics (sidestep.sim.mujoco_plant; the
# mujoco extra): the command reaches the wheels at once (no latency, the exact pose, free
# compute, as in the ideal loop), and the wheels' motors, mass, friction and contacts decide the
# motion. Each figure names its source; "assumed" marks a figure no specification gives.
name: mujoco
engine: mujoco
# Clearpath Jackal spec sheet: weight 17 kg.
mass: 17.0
# jackal_description, urdf/jackal.urdf.xacro: wheel_radius 0.098, track 0.37559 (the spec
# sheet's 0.37 m), wheel_width 0.040; the wheel link's mass 0.477 kg and base_link's inertia
# (16.523 kg: ixx 0.3136, iyy 0.3922, izz 0.4485 kg·m²) are in sim/mujoco_model.py.
wheel_radius: 0.098
track: 0.37559
# assumed: rubber tyres on a hard indoor floor.
friction: 1.0
# MuJoCo's default timestep (its documentation, <option timestep>: 0.002 s).
timestep: 0.002
# assumed: a wheel-velocity loop stiff enough to follow a step in tens of milliseconds
# (k_v = 5 N·m·s/rad on the wheel's reflected inertia m r²/2 ≈ 0.08 kg·m²: τ ≈ 16 ms).
motor_gain: 5.0
