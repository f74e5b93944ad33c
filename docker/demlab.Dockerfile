# demlab engine image: Debian bookworm, the same package script as CI, a Release build.
#   docker build -f docker/demlab.Dockerfile -t demlab .
#   docker run --rm -v "$PWD/results:/demlab/results" demlab pack scenarios/quick.toml
# One image per co-simulation service (solver, controller, analyzer) and a compose file follow with
# the co-simulation issue. No container engine runs on the development machines, so this file is not
# built in CI; scripts/install-deps.sh and scripts/build.sh, which it runs, are.
FROM debian:bookworm
WORKDIR /demlab
COPY . /demlab
RUN bash scripts/install-deps.sh && bash scripts/build.sh && rm -rf /var/lib/apt/lists/*
ENTRYPOINT ["/demlab/build/cli/demlab"]
CMD ["pack", "scenarios/quick.toml"]
