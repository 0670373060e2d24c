"""bladestrike: impact analysis of rotating beams struck by a particle.

Modules, data flowing one way (beam -> quadratures -> rotating solution -> impact ->
kernel -> results):

    beam        Beam: properties, validation, derived values (EI, time scale, gamma)
    modes       cantilever roots and stable eigenfunctions with derivatives
    quadrature  modal integrals, computed once per (beam, n) and cached
    rotating    eigen-solution at a hub speed: frequencies and M-orthonormal modes
    impact      rigid impact (restitution) and the contact dashpot's restitution law
    impact_model  ImpactModel: the validated choice and parameters of an impact model
    contact     numba kernels of the contact-spring impact (closed-form contact phase)
    pulse       numba kernels of the soft-body force pulse (closed-form Duhamel)
    kernel      numba kernels: closed-form modal superposition, certified peak search
    strike      Python API of strikes: validate, allocate, call kernels, wrap results
    outputs     every output quantity declared once (name, dtype, unit, meaning)
    validation  legal option values and range checks
    atomic      atomic file output
    scene       campaign scene files (TOML): validation
    sampling    seeded, block-reproducible random strike parameters
    campaign    the campaign driver: resumable, atomic Parquet chunks
    store       campaign directories: local paths or pyarrow.fs URLs, atomic writes
    distributed campaign chunks as tasks on a Dask cluster
    summary     campaign statistics and exceedance probabilities
    paper       reproduction of the reference paper's figures
    bench       error against run time of the kernel, the mode count and solve_ivp
    cli         the command line
"""

__version__ = "0.1.0"

from .beam import PAPER_BEAM, Beam  # noqa: E402
from .rotating import RotatingSolution, rotating_solution  # noqa: E402
from .strike import (  # noqa: E402
    LinearValidityWarning,
    StrikeResult,
    response_series,
    strike,
    strike_many,
)

__all__ = ["Beam", "PAPER_BEAM", "RotatingSolution", "rotating_solution", "StrikeResult",
           "LinearValidityWarning", "strike", "strike_many", "response_series", "__version__"]
