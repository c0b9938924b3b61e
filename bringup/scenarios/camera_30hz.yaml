# Cameras at 30 Hz instead of 20 Hz (pipeline scaling with rate). Every sensor rate must divide the
# physics rate: 1200 Hz instead of 1000 Hz.
physics_rate_hz: 1200
camera: {rate_hz: 30}
