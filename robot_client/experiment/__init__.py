"""`hermes experiment`: the seed paper's evaluation, on any map (spots, trials, report, plots)."""
