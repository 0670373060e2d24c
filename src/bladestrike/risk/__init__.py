"""Risk answers from campaigns and scenes: statistics, summaries, rare-event probabilities,
sensitivities and the report.

    statistics   Wilson and randomised-QMC intervals, thresholds, exceedance curves
    summary      a campaign's statistics (text, JSON) and its picture
    figures      the exceedance grid and sensitivity bars shared by summary and report
    probability  rare exceedance probabilities: subset simulation, importance sampling, MC
    sensitivity  Sobol' first-order and total indices of an output
    report       the self-contained HTML report of a campaign
"""
