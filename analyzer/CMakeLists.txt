# analyzer (issue: co-simulation service). Empty until then.
