"""Strikes: the validated Python API over the kernels. Each module validates, allocates,
calls its kernels (the file of the same name in :mod:`bladestrike.kernels`, where there is
one) and wraps the results.

    single          strike(): one strike, a StrikeResult
    batch           strike_many(): a batch of strikes at one speed, the registry's columns
    sequence        sequence_many(): impact sequences (re-contacts, flocks)
    changing_speed  profile_strike_many(): strikes under a hub speed profile
    location_table  the tip and root maxima of a batch from a table over the location
    mode_count      modes = "auto": the converged number of modes, by doubling
    spanwise        the stations and output coefficients of the spanwise outputs
    free_response   output coefficients, modal spectrum, time series of free responses
    result          StrikeResult: one strike, its time history and beam shapes
    checks          the checks of a batch of strikes shared by the APIs
    threads         serial kernels over ranges of strikes on a kept thread pool
"""
