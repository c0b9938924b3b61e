# Cameras of 1440x960 pixels (twice each dimension, the same field of view: focal length doubled).
camera: {width: 1440, height: 960, focal_px: 1000}
