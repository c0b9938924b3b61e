# Low flight: near scene, large disparities.
trajectory: {altitude_m: 20, altitude_amplitude_m: 2}
