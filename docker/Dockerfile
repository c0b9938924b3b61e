# flexstereo images. Build stage: Debian 12 with the -dev packages; runtime stage: only the runtime
# libraries, the `flexstereo` binary, bringup/ and the message definitions.
#   docker build -f docker/Dockerfile -t flexstereo .        (from the repository root)
#   docker run --rm --network host -v $PWD/results:/data flexstereo launch /opt/flexstereo/bringup/single_host.yaml ...
FROM debian:bookworm AS build
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLEXSTEREO_BUILD_TESTS=OFF \
      -DFLEXSTEREO_BUILD_BENCHMARKS=OFF -DCMAKE_INSTALL_PREFIX=/opt/flexstereo \
 && cmake --build /build -j"$(nproc)" --target flexstereo \
 && cmake --install /build

FROM debian:bookworm-slim AS runtime
RUN apt-get update && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 fastdds-tools libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libopencv-calib3d406 libopencv-features2d406 libopengv1 libyaml-cpp0.7 libspdlog1.10 libfmt9 libtinyxml2-9 libtiff6 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/flexstereo /opt/flexstereo
COPY bringup /opt/flexstereo/bringup
COPY idl /opt/flexstereo/share/flexstereo/idl
ENV PATH=/opt/flexstereo/bin:$PATH
ENTRYPOINT ["flexstereo"]
CMD ["--help"]
