# The deployment in containers (docs/deployment.md): a Fast DDS Discovery Server, the onboard stack and
# the ground station. Every service uses its host's network (network_mode: host): DDS discovery,
# the radio link and the addresses are the host's own, and the same file serves one host or two
# (docs/deployment.md: two machines). Config is mounted, not baked in: ../bringup (launch files,
# params, QoS XML) and ../security (DDS-Security files, scripts/make-test-ca.sh security; the keys must
# be readable by uid 10001, the images' user). The root filesystems are read-only; /data is a volume.
#   podman-compose -f docker/compose.yaml up -d         (or docker compose; images: docs/deployment.md)
# Overrides, from the environment (or a .env file next to this one):
#   FLEXSTEREO_DISCOVERY_SERVER  ROS_DISCOVERY_SERVER of onboard and ground (default 127.0.0.1:11811,
#                                this host's server; empty: multicast discovery, no server needed)
#   FLEXSTEREO_DISCOVERY_ADDRESS the address the Discovery Server listens on (default 127.0.0.1)
#   ONBOARD_PARTICIPANT / GROUND_PARTICIPANT  flexstereo_link_secure / flexstereo_ground_secure: DDS-Security
#   FLEXSTEREO_ONBOARD_IMAGE / FLEXSTEREO_GROUND_IMAGE  image names (default flexstereo-onboard / -ground)
# The ground recording lands in the `ground-data` volume (ground.mcap; `flexstereo mcap info`).
# scripts/test-deploy.sh runs this file with podman-compose on network namespaces (one per host).
version: "3.7"

x-flexstereo: &common
  network_mode: host
  read_only: true
  tmpfs: [/tmp]
  ulimits:
    nofile: {soft: 20000, hard: 20000}
    nproc: {soft: 4096, hard: 4096}
  restart: unless-stopped

services:
  discovery:
    <<: *common
    image: ${FLEXSTEREO_GROUND_IMAGE-flexstereo-ground}
    entrypoint: ["fast-discovery-server", "-i", "0", "-l", "${FLEXSTEREO_DISCOVERY_ADDRESS-127.0.0.1}", "-p", "11811"]
    command: []
    healthcheck: {disable: true}

  onboard:
    <<: *common
    image: ${FLEXSTEREO_ONBOARD_IMAGE-flexstereo-onboard}
    build: {context: .., dockerfile: docker/Dockerfile, target: onboard}
    environment:
      ROS_DOMAIN_ID: "0"
      ROS_DISCOVERY_SERVER: "${FLEXSTEREO_DISCOVERY_SERVER-127.0.0.1:11811}"
      FLEXSTEREO_PARTICIPANT: "${ONBOARD_PARTICIPANT-flexstereo_link}"
    shm_size: 512m              # SHM transport segments between the onboard stages
    volumes:
      - ${FLEXSTEREO_BRINGUP_DIR-../bringup}:/etc/flexstereo/bringup:ro
      - ${FLEXSTEREO_SECURITY_DIR-../security}:/etc/flexstereo/security:ro
      - onboard-data:/data

  ground:
    <<: *common
    image: ${FLEXSTEREO_GROUND_IMAGE-flexstereo-ground}
    build: {context: .., dockerfile: docker/Dockerfile, target: ground}
    environment:
      ROS_DOMAIN_ID: "0"
      ROS_DISCOVERY_SERVER: "${FLEXSTEREO_DISCOVERY_SERVER-127.0.0.1:11811}"
      FLEXSTEREO_PARTICIPANT: "${GROUND_PARTICIPANT-flexstereo_ground}"
    volumes:
      - ${FLEXSTEREO_BRINGUP_DIR-../bringup}:/etc/flexstereo/bringup:ro
      - ${FLEXSTEREO_SECURITY_DIR-../security}:/etc/flexstereo/security:ro
      - ground-data:/data

volumes:
  onboard-data:
  ground-data:
