"""Time limits of the tests' child processes and waits [s], so that a hang fails a test in
minutes instead of using up CI's time (pyproject.toml's [tool.pytest.ini_options] timeout
is the limit of a whole test).

A command of bladestrike compiles the kernels it needs when numba's cache is empty, as on
CI's first run: a cold ``bladestrike strike`` took 54 s and a cold 2,000-strike campaign
65 s on 2 cores (2026-12-23), so a child process gets ten times that.
"""

#: One bladestrike command or a short child process (git, a pseudo-terminal's child).
SUBPROCESS_TIMEOUT = 600
#: A child that builds a wheel, installs it or compiles every kernel from an empty cache.
COMPILE_TIMEOUT = 1500
#: A thread or a cluster the test waits for.
WAIT_TIMEOUT = 600
