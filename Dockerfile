# emsopt in a container: the CLI and the FMU library, as ./install.sh lays them out, for the
# Kubernetes sweep in deploy/k8s. Built from this repository:
#   docker build -t emsopt:0.1.0 .
FROM rust:1.89-bookworm AS build
# The FMU library for both platforms install.sh builds: linux64 linked against glibc 2.28 by
# zig (cargo-zigbuild), win64 cross-built by mingw-w64.
RUN apt-get update -qq \
  && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
     gcc-mingw-w64-x86-64 python3-venv \
  && rm -rf /var/lib/apt/lists/* \
  && rustup target add x86_64-pc-windows-gnu \
  && python3 -m venv /opt/zig \
  && /opt/zig/bin/pip install --quiet cargo-zigbuild==0.24.1 ziglang==0.17.1
ENV PATH=/opt/zig/bin:$PATH
WORKDIR /src
COPY . .
RUN PREFIX=/opt/emsopt ./install.sh && strip /opt/emsopt/bin/emsopt \
  && test -f /opt/emsopt/lib/emsopt/emsopt_fmu.dll

FROM debian:bookworm-slim
COPY --from=build /opt/emsopt /opt/emsopt
COPY sweeps /opt/emsopt/share/sweeps
COPY scenarios /opt/emsopt/share/scenarios
ENV PATH=/opt/emsopt/bin:$PATH
# A sweep's points are independent: one core per pod (see deploy/k8s/sweep-job.yaml).
ENV RAYON_NUM_THREADS=1
USER 65534:65534
WORKDIR /results
ENTRYPOINT ["emsopt"]
CMD ["--help"]
