# The co-simulation as three containers over TCP, with a results volume.
#   docker build -f docker/base.Dockerfile -t demlab-base .
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from controller
# The controller's exit code is the run's (0 complete, 4 solver lost). The same topology without
# containers: docker/launch.sh (what CI tests).
services:
  solver:
    build: { context: .., dockerfile: docker/solver.Dockerfile }
    volumes: [results:/results]
  analyzer:
    build: { context: .., dockerfile: docker/analyzer.Dockerfile }
    depends_on: [solver]
  controller:
    build: { context: .., dockerfile: docker/controller.Dockerfile }
    depends_on: [solver, analyzer]
    volumes: [results:/results]
    command: ["scenarios/quick.toml", "--out", "/results/quick"]
volumes:
  results: {}
