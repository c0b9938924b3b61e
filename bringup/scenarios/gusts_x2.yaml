# Gusts twice as strong as the calibration flight's (the wing model is identified on calm days).
disturbance: {gust_mean_n: 2.0, gust_sigma_n: 0.2}
