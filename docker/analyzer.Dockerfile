# analyzer: subscribes to the solver's data, publishes chain reports on PUB tcp 5557.
FROM demlab-base
EXPOSE 5557
ENTRYPOINT ["analyzer", "--connect-data", "tcp://solver:5556", "--bind", "tcp://0.0.0.0:5557"]
