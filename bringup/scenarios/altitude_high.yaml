# High flight: far scene, small disparities.
trajectory: {altitude_m: 80, altitude_amplitude_m: 6}
