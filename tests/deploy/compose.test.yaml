# scripts/test-deploy.sh's override of docker/compose.yaml: the simulator at a quarter of real time
# (50 Hz estimates, 5 Hz pairs: a load the 2-core test machine sustains) for at most 300 s.
services:
  onboard:
    command: ["--arg", "sim_rate=0.25", "--arg", "duration=300"]
