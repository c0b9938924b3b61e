# The deployment on one Docker host (docs/deployment.md): onboard stack, ground station and a Fast DDS
# Discovery Server on one network without relying on multicast. Config is mounted, not baked in:
# ../bringup (launch files, params, QoS XML) and ../security (DDS-Security files, made with
# scripts/make-test-ca.sh security).
#   docker compose -f docker/compose.yaml up --build
#   ONBOARD_PARTICIPANT=flexstereo_link_secure GROUND_PARTICIPANT=flexstereo_ground_secure \
#     docker compose -f docker/compose.yaml up          # DDS-Security on the link
# The ground recording lands in the `ground-data` volume (ground.mcap; `flexstereo mcap info`).
# scripts/test-deploy.sh runs the same bringup, environment and mounts in podman on network namespaces.
name: flexstereo

x-flexstereo: &common
  environment:
    ROS_DOMAIN_ID: "0"
    ROS_DISCOVERY_SERVER: "10.213.7.3:11811"
  volumes:
    - ../bringup:/etc/flexstereo/bringup:ro
    - ../security:/etc/flexstereo/security:ro
  ulimits:
    nofile: {soft: 20000, hard: 20000}
    nproc: {soft: 4096, hard: 4096}
  restart: unless-stopped

services:
  discovery:
    image: flexstereo-ground
    build: {context: .., dockerfile: docker/Dockerfile, target: ground}
    entrypoint: ["fastdds", "discovery", "-i", "0", "-l", "10.213.7.3", "-p", "11811"]
    networks: {link: {ipv4_address: 10.213.7.3}}
    restart: unless-stopped

  onboard:
    <<: *common
    image: flexstereo-onboard
    build: {context: .., dockerfile: docker/Dockerfile, target: onboard}
    command: ["--arg", "participant=${ONBOARD_PARTICIPANT:-flexstereo_link}"]
    shm_size: 512m              # SHM transport segments between the onboard stages
    volumes:
      - ../bringup:/etc/flexstereo/bringup:ro
      - ../security:/etc/flexstereo/security:ro
      - onboard-data:/data
    networks: {link: {ipv4_address: 10.213.7.1}}
    depends_on: [discovery]

  ground:
    <<: *common
    image: flexstereo-ground
    build: {context: .., dockerfile: docker/Dockerfile, target: ground}
    command: ["--arg", "participant=${GROUND_PARTICIPANT:-flexstereo_ground}"]
    volumes:
      - ../bringup:/etc/flexstereo/bringup:ro
      - ../security:/etc/flexstereo/security:ro
      - ground-data:/data
    networks: {link: {ipv4_address: 10.213.7.2}}
    depends_on: [discovery]

networks:
  link:
    ipam: {config: [{subnet: 10.213.7.0/24}]}

volumes:
  onboard-data:
  ground-data:
