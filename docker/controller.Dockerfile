# load-controller: owns the run; writes the results folder into the /results volume (shared with the
# solver, which writes its checkpoints there at the same path).
FROM demlab-base
ENTRYPOINT ["load-controller", "--connect-control", "tcp://solver:5555", "--connect-data", "tcp://solver:5556", "--connect-chains", "tcp://analyzer:5557"]
CMD ["scenarios/quick.toml", "--out", "/results/quick"]
