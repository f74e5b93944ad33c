# demlab build image: Debian bookworm, the same package script and build as CI. The three service
# images below start from it; `demlab` (pack, run, bench) is in it too.
#   docker build -f docker/base.Dockerfile -t demlab-base .
# No container engine runs on the development machines, so these files are not built in CI; the
# plain launcher docker/launch.sh starts the same three processes with the same configuration, and
# CI runs that (tests/integration/launcher_test.cpp).
FROM debian:bookworm
WORKDIR /demlab
COPY . /demlab
RUN bash scripts/install-deps.sh && bash scripts/build.sh && rm -rf /var/lib/apt/lists/*
ENV PATH=/demlab/build/cli:/demlab/build/solver:/demlab/build/controller:/demlab/build/analyzer:$PATH
ENTRYPOINT ["demlab"]
CMD ["run", "scenarios/quick.toml", "--out", "/results/quick"]
