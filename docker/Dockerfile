# flexstereo images (docs/deployment.md). From the repository root, after scripts/make-base-images.sh
# (debian:bookworm and debian:bookworm-slim built from Debian packages; no registry needed):
#   podman build --format docker -f docker/Dockerfile --target onboard -t flexstereo-onboard .
#   podman build --format docker -f docker/Dockerfile --target ground  -t flexstereo-ground .
# (`--format docker` keeps the HEALTHCHECK; Docker's own `docker build` takes the same file.)
#
# Where the installed flexstereo comes from (build argument FLEXSTEREO_INSTALL):
#   source    (default) the `build` stage: Debian 12 with the build packages (scripts/install-deps.sh
#             --build-only) compiles flexstereo from this context. A cold build costs the -dev packages
#             and a full compile (~10+ min on 2 cores). Its compiler runs through ccache with
#             CCACHE_DIR=/ccache and CCACHE_BASEDIR=/src; mount a cache there to reuse it, e.g. the
#             host's, which then hits for the host's own build tree in <clone>/build:
#               podman build -v /var/cache/flexstereo/ccache:/ccache ...
#   prebuilt  an install tree that is already built, `cmake --install BUILD --prefix docker/prebuilt`
#             (a Debian 12 build: the runtime stage installs the libraries of Debian 12). No compiler
#             runs; scripts/test-deploy.sh builds its images this way from the build tree it tests,
#             since the deploy suite must not compile the product a second time.
# runtime: bookworm-slim with the shared libraries the binary needs (checked with ldd when it is
# built), the Discovery Server (fast-discovery-server) and an unprivileged user (uid 10001). Only
# bin/flexstereo is taken from the install tree; bringup/ lives in /etc/flexstereo/bringup, where the
# compose file mounts the deployment's own copy over it. The root filesystem may be read-only at run
# time (compose: read_only, tmpfs /tmp); /data is the one writable place (a volume).
# onboard / ground: the two roles, differing in what they launch and in their healthcheck
# (`flexstereo health` over /diagnostics).
ARG FLEXSTEREO_INSTALL=source

FROM debian:bookworm AS build
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --build-only && rm -rf /var/lib/apt/lists/*
COPY . /src
ENV CCACHE_DIR=/ccache CCACHE_BASEDIR=/src CCACHE_NOHASHDIR=1
RUN cmake -S /src -B /src/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLEXSTEREO_BUILD_TESTS=OFF \
      -DFLEXSTEREO_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache \
 && cmake --build /src/build -j"$(nproc)" --target flexstereo \
 && cmake --install /src/build --prefix /opt/flexstereo

FROM build AS install-source

FROM scratch AS install-prebuilt
COPY docker/prebuilt/ /opt/flexstereo/

FROM install-${FLEXSTEREO_INSTALL} AS install

# libs: Debian's packages of the binary's NEEDED libraries (objdump -p | dpkg -S) and of the Discovery
# Server, installed with their dependencies; then the files the two programs load (ldd) that
# bookworm-slim does not already have are collected in /closure. The packages also pull in what the
# programs never load (GDAL's data, Mesa, LLVM, Python: ~450 MB), so only the closure goes on.
FROM debian:bookworm-slim AS libs
RUN dpkg-query -W -f '${Package}\n' >/base-packages \
 && apt-get update && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 fastdds-tools libopengv1 libyaml-cpp0.7 libspdlog1.10 libfmt9 libtinyxml2-9 \
      libzstd1 liblz4-1 zlib1g libpng16-16 libturbojpeg0 libtiff6 libopencv-core406 libopencv-imgproc406 \
      libopencv-calib3d406 libopencv-features2d406 libopencv-flann406 libopencv-video406
COPY --from=install /opt/flexstereo/bin/flexstereo /opt/flexstereo/bin/flexstereo
RUN set -e; mkdir -p /closure/usr/bin; cp /usr/bin/fast-discovery-server /closure/usr/bin/; \
    for lib in $(ldd /opt/flexstereo/bin/flexstereo /usr/bin/fast-discovery-server | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | sort -u); do \
      pkg=$(dpkg -S "$(readlink -f "$lib")" | cut -d: -f1); \
      dir=$(readlink -f "$(dirname "$lib")"); \
      grep -qx "$pkg" /base-packages || { mkdir -p "/closure$dir"; cp -L "$lib" "/closure$dir/"; }; \
    done; \
    mkdir -p /closure/usr/share/doc; \
    for pkg in $(dpkg -S $(find /closure -type f | sed 's,^/closure,,') 2>/dev/null | cut -d: -f1 | sort -u); do \
      cp -a --parents /usr/share/doc/$pkg/copyright /closure 2>/dev/null || true; \
    done

FROM debian:bookworm-slim AS runtime
COPY --from=libs /closure/ /
COPY --from=install /opt/flexstereo/bin/flexstereo /opt/flexstereo/bin/flexstereo
# Fails the build when a library is missing.
RUN ldconfig && ! ldd /opt/flexstereo/bin/flexstereo /usr/bin/fast-discovery-server | grep 'not found' \
 && useradd --system --uid 10001 --user-group --home-dir /data --create-home flexstereo
COPY bringup /etc/flexstereo/bringup
COPY idl /opt/flexstereo/share/flexstereo/idl
COPY docker/onboard-entrypoint.sh docker/ground-entrypoint.sh docker/healthcheck.sh /opt/flexstereo/bin/
ENV PATH=/opt/flexstereo/bin:$PATH HOME=/data
# Unprivileged at run time; /data holds the prior (onboard) or the recordings (ground).
USER flexstereo
WORKDIR /data
ENTRYPOINT ["flexstereo"]
CMD ["--help"]

# healthcheck.sh: `flexstereo health` with the container's participant profile (FLEXSTEREO_PARTICIPANT)
# and the QoS files of /etc/flexstereo/bringup; exit 0 when the required components report OK/WARN.
FROM runtime AS onboard
ENV FLEXSTEREO_PARTICIPANT=flexstereo_link FLEXSTEREO_HEALTH_REQUIRE=/flexstereo/vision,/flexstereo/filter,/flexstereo/depth
HEALTHCHECK --interval=30s --timeout=15s --start-period=90s --retries=3 CMD ["healthcheck.sh"]
ENTRYPOINT ["onboard-entrypoint.sh"]
CMD []

# The ground station is healthy when the aircraft's diagnostics reach it over the link.
FROM runtime AS ground
ENV FLEXSTEREO_PARTICIPANT=flexstereo_ground FLEXSTEREO_HEALTH_REQUIRE=/flexstereo/filter,/flexstereo/depth
HEALTHCHECK --interval=30s --timeout=15s --start-period=30s --retries=3 CMD ["healthcheck.sh"]
ENTRYPOINT ["ground-entrypoint.sh"]
CMD []
