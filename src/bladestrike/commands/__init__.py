"""The command line and the jobs behind its commands.

    cli         the argument parser and one function per command
    paper       the reference paper's Figs. 2-11 (CSV tables and pictures)
    bench       error against run time: peak tolerance, mode count, numpy and solve_ivp
    precompile  every kernel compiled ahead of time into numba's cache
"""
