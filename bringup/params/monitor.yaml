# monitor component (docs/monitor.md); `flexstereo monitor` sets period_s/duration_s/once/json/all from its
# options. Every key optional; defaults shown.
period_s: 1.0              # report period [s]
duration_s: 0.0            # stop (exit 0) after this long [s]; 0 = until shutdown
once: false                # print only the final report
json: false                # one JSON object per report and line
all: false                 # also subscribe heavy types (not over a thin radio link)
heavy_types: [flexstereo_msgs/msg/StereoImagePair, sensor_msgs/msg/Image, sensor_msgs/msg/PointCloud2,
              stereo_msgs/msg/DisparityImage]
rate_window_s: 2.0         # rates over this sliding window [s]
latency_samples: 1000      # percentiles over the most recent samples
max_stamp_age_s: 3600.0    # |reception - header stamp| beyond this: stamps are not wall-clock time
discovery_period_s: 0.2    # how often the topic graph is checked for new writers [s]
estimate_topic: baseline   # relative to the namespace
prior_topic: prior
summary_topic: depth/summary
diagnostics_topic: /diagnostics
