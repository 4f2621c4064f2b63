# The comparison condition of issue 27, part 3: the jackal preset (its actuators' limits and
# response, its pose noise and delay, its lidar) with one control period of command latency,
# 0.1 s at BARN's 10 Hz, and compute not charged. The latency is the issue's "one period"; it is
# not a measured Jackal figure. Charged compute is left out because on a shared machine it
# measures the machine's load, not the method (docs/plant.md).
preset: jackal
name: jackal_late
latency: 0.1
charge_compute: false
