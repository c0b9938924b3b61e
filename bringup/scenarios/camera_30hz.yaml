# Cameras at 30 Hz instead of 20 Hz (pipeline scaling with rate).
camera: {rate_hz: 30}
