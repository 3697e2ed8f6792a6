"""Analysis of simulated maps: comparison with the closed forms, boundaries by bisection,
the paper's claims, file summaries, the paper reproduction and batch reports."""
