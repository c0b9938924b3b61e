# flexstereo images (docs/deployment.md). From the repository root:
#   docker build -f docker/Dockerfile --target onboard -t flexstereo-onboard .
#   docker build -f docker/Dockerfile --target ground  -t flexstereo-ground .
# or `docker compose -f docker/compose.yaml up --build`.
# build: Debian 12 with the -dev packages (scripts/install-deps.sh), compiles and installs `flexstereo`.
# runtime: bookworm-slim with only the shared libraries the binary links, fastdds-tools (Discovery
# Server) and openssl; bringup/ lives in /etc/flexstereo/bringup, where compose mounts the deployment's
# own copy over it. onboard / ground: the two roles, differing only in what they launch.
FROM debian:bookworm AS build
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLEXSTEREO_BUILD_TESTS=OFF \
      -DFLEXSTEREO_BUILD_BENCHMARKS=OFF -DCMAKE_INSTALL_PREFIX=/opt/flexstereo \
 && cmake --build /build -j"$(nproc)" --target flexstereo \
 && install -D /build/bin/flexstereo /opt/flexstereo/bin/flexstereo

FROM debian:bookworm-slim AS runtime
# The binary's NEEDED libraries (objdump -p | dpkg -S), the Discovery Server tool, openssl.
RUN apt-get update && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 fastdds-tools libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libopencv-calib3d406 libopencv-features2d406 libopencv-flann406 libopengv1 \
      libyaml-cpp0.7 libspdlog1.10 libfmt9 libtinyxml2-9 libzstd1 liblz4-1 openssl \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/flexstereo /opt/flexstereo
COPY bringup /etc/flexstereo/bringup
COPY idl /opt/flexstereo/share/flexstereo/idl
COPY docker/onboard-entrypoint.sh /opt/flexstereo/bin/onboard-entrypoint.sh
ENV PATH=/opt/flexstereo/bin:$PATH
# Unprivileged at run time; /data holds the prior (onboard) or the recordings (ground).
RUN useradd --system --uid 10001 --home-dir /data --create-home flexstereo
USER flexstereo
WORKDIR /data
ENTRYPOINT ["flexstereo"]
CMD ["--help"]

FROM runtime AS onboard
ENTRYPOINT ["onboard-entrypoint.sh"]
CMD []

FROM runtime AS ground
ENTRYPOINT ["flexstereo", "launch", "/etc/flexstereo/bringup/ground.yaml", "--arg", "out=/data/ground.mcap"]
CMD []
